"""natsim generators: pure numpy geometry and simulation, one module per family.

Every generator yields a sequence of :class:`~natsim.generators.geometry.Stage`
objects; nothing here imports mitsuba.
"""
