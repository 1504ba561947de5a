"""Force elements: joint resistance, plane contact, belts, springs, the settling damper,
and the element types a scenario file can name (:mod:`rearimpact.forces.registry`)."""
