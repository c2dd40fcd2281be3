# Thermo-mechanical coupling (plastic-work heating, thermal softening, the
# schedule between the explicit and implicit clocks) lands here after issue #3.
