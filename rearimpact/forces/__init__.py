"""Force elements and the element types a scenario file can name.

Joint resistance, plane contact, belts, springs and the settling damper; the types are
listed in :mod:`rearimpact.forces.registry`.
"""
