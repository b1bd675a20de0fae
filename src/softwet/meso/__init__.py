"""Mesoscopic gradient-dynamics model (sec:mesomodel-summ): energy, equilibria and branches."""
