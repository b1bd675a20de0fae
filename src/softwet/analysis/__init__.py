"""Analysis of computed states: liquid angle, contact-line quantities, profiles; the
rigid-substrate sessile drop with gravity (the Young-Laplace oracle, ``sessile_drop``)."""

from softwet.analysis.contact_angle import liquid_angle
from softwet.analysis.sessile import SessileDrop, sessile_drop

__all__ = ["SessileDrop", "liquid_angle", "sessile_drop"]
