"""Row layouts of the tables the plane-contact kernels read and write.

A packed plane (:data:`PLANE_COLUMNS`: the plane and its :class:`~rearimpact.forces.
contact_law.ContactLaw`), a plane placed in B1 (:data:`FRAME_COLUMNS`), a sphere's scratch
row (:data:`SPHERE_COLUMNS`), a pair's output row (:data:`PAIR_COLUMNS`), a pair's friction
states (:data:`STATE_COLUMNS`) and the group's pair table (:data:`PAIR_SLOT` ...). The
kernels of :mod:`rearimpact.forces.contact_law` and :mod:`rearimpact.forces.contact_kernel`
index them by these columns, compiled in as constants.
"""

PLANE_COLUMNS = 27
"""Row layout of a packed plane, in the frame the plane is fixed in: :data:`ORIGIN` [m],
:data:`NORMAL`, :data:`AXIS_U`, :data:`AXIS_V` (3 each), :data:`HALF_U`, :data:`HALF_V`,
:data:`TAPER` [m], then the law from :data:`LAW_K0` to :data:`LAW_FRAME_STIFFNESS` (SI
units)."""
ORIGIN, NORMAL, AXIS_U, AXIS_V = 0, 3, 6, 9
"""First column of the plane's origin, normal and in-plane axes (3 each); also the layout
of a plane placed in B1 (:data:`FRAME_COLUMNS`)."""
HALF_U, HALF_V, TAPER = 12, 13, 14
LAW_K0, LAW_K1, LAW_S, LAW_H, LAW_ONE_MINUS_H, LAW_MU, LAW_C = 15, 16, 17, 18, 19, 20, 21
LAW_V_SWITCH, LAW_SLIP_DISTANCE, LAW_DAMPING_DEPTH = 22, 23, 24
LAW_THICKNESS, LAW_FRAME_STIFFNESS = 25, 26
"""Columns of the law (:class:`~rearimpact.forces.contact_law.ContactLaw`; ``LAW_H`` its
``H = 1 - E``)."""
FRAME_COLUMNS = 12
"""Row layout of a plane placed in B1: :data:`ORIGIN` [m], :data:`NORMAL`, :data:`AXIS_U`,
:data:`AXIS_V` (3 each)."""
SPHERE_COLUMNS = 23
"""Row layout of a sphere's scratch output (the columns below, B1 vectors of 3)."""
SPHERE_Y, SPHERE_X, SPHERE_WEIGHT, SPHERE_GRADIENT = 0, 1, 2, 3
"""Faded penetration ``y = w·x`` [m], penetration ``x`` [m], edge weight ``w`` [-] and the
gradient of ``y`` with respect to the centre [-] (3)."""
SPHERE_CENTRE, SPHERE_POINT, SPHERE_VELOCITY, SPHERE_PLANE_VELOCITY = 6, 9, 12, 15
"""Centre [m], contact point [m], velocity of the sphere's body point at the centre and of
the plane body's point there [m/s] (3 each)."""
SPHERE_RATE, SPHERE_SHARE, SPHERE_FORCE = 18, 19, 20
"""``dy/dt`` [m/s], force share ``∂Y/∂y`` [-], force on the sphere's body at its centre
[N] (3)."""
PAIR_COLUMNS = 24
"""Row layout of a pair's (sphere's or segment's) output (the columns below)."""
PAIR_Y, PAIR_SHARE, PAIR_NORMAL, PAIR_ENERGY = 0, 1, 2, 3
"""``Y`` [m], normal share ``A = Σ s_i·w_i`` [-], normal force ``A·Fn`` [N] and the
unloading-curve energy ``V`` [J]."""
PAIR_FORCE, PAIR_POINT, PAIR_VELOCITY, PAIR_BRISTLE_ENERGY = 4, 7, 10, 13
"""Resultant force on the body [N], contact point [m], the body point's velocity [m/s]
(3 each, B1) and the friction bristles' elastic energy [J]."""
PAIR_PLANE_VELOCITY, PAIR_FRICTION = 14, 17
"""Velocity of the plane body's point at the contact point [m/s] (zero for a fixed plane)
and the friction force [N] (3 each, B1)."""
PAIR_HYSTERESIS, PAIR_RATE, PAIR_DAMPING, PAIR_FRICTION_LOSS = 20, 21, 22, 23
"""The hysteresis's dissipated power [W], ``dY/dt`` [m/s], the damping's and the
friction's dissipated power [W]."""
DISSIPATION_TERMS = ("hysteresis", "damping", "friction")
"""What a plane contact books its dissipated power in, term by term."""
STATE_COLUMNS = 4
"""Continuous states of a pair: the bristle load ``q`` [N] (3, B1, from
:data:`STATE_BRISTLE`) and the lagged normal force ``N_f`` [N] (:data:`STATE_LOAD`; see
:class:`ContactLaw`)."""
STATE_BRISTLE, STATE_LOAD = 0, 3
PAIR_SLOT, PAIR_PLANE, PAIR_FIRST, PAIR_END = 0, 1, 2, 3
"""Columns of a pair in the group's pair table: body slot, plane row, first and
one-past-last sphere."""
