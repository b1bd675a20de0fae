"""Analysis of computed states: liquid angle, contact-line quantities, profiles."""

from softwet.analysis.contact_angle import liquid_angle

__all__ = ["liquid_angle"]
