"""Load an occupant URDF (with spherical joints) into a Pinocchio model.

urdfdom, behind ``pin.buildModelFromUrdf``, rejects ``type="spherical"``, so the file is
read by :mod:`rearimpact.model.urdf_reader` and the ``pin.Model`` is built joint by joint:

- the root link gets a free-flyer joint named ``root`` (the floating pelvis);
- ``spherical`` -> ``pin.JointModelSpherical``; ``revolute``/``continuous`` ->
  ``pin.JointModelRevoluteUnaligned`` about the URDF axis (any direction);
- ``fixed`` joints are merged: the child's inertia is added to its parent's joint;
- every link gets a body frame and every collision sphere an operational frame named
  ``<link>/<collision name>``;
- the ``<roles>`` mapping (:mod:`rearimpact.model.roles`) is read and each name it gives
  checked; :meth:`Occupant.check_roles` requires every role (``build`` calls it).

The conventions a file must follow are in ``urdf/README.md``. A file that breaks them
raises :class:`~rearimpact.exceptions.ModelError` naming the file and the element.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from rearimpact.checks import bad_value
from rearimpact.exceptions import ModelError
from rearimpact.model.roles import Roles, declared_roles
from rearimpact.model.urdf_reader import Joint, Link, Robot, Sphere, Visual, read_urdf

MOVING_TYPES = ("spherical", "revolute", "continuous")
ALLOWED_TYPES = (*MOVING_TYPES, "fixed")


@dataclass(frozen=True)
class ContactSphere:
    """A collision sphere: the contact primitive of a body segment.

    Attributes:
        name: collision element name, unique in the file.
        link: link the sphere belongs to.
        joint_id: Pinocchio joint that carries the link.
        center: sphere centre in that joint's frame [m].
        radius: sphere radius [m].
    """

    name: str
    link: str
    joint_id: int
    center: np.ndarray
    radius: float


@dataclass(frozen=True)
class VisualShape:
    """A visual primitive for drawing.

    Attributes:
        link: link the shape belongs to.
        joint_id: Pinocchio joint that carries it.
        placement: 4x4 pose of the shape in the joint frame (URDF geometry convention:
            boxes centred, cylinders along local z) [m].
        kind: ``"box"``, ``"cylinder"`` or ``"sphere"``.
        size: box (x, y, z) edge lengths, cylinder (radius, length), sphere (radius,) [m].
        rgba: colour, components in [0, 1].
    """

    link: str
    joint_id: int
    placement: np.ndarray
    kind: str
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class Occupant:
    """An occupant model ready for simulation.

    Attributes:
        path: the URDF it was loaded from.
        root: the root link (the floating pelvis of an occupant).
        model: Pinocchio model, joint 1 the free-flyer ``root`` at the root link.
        link_joint: joint id carrying each link (fixed-joint children map to their parent's).
        link_placement: 4x4 pose of each link frame in its joint frame.
        spheres: collision spheres, in file order.
        visuals: visual primitives, in file order.
        fixed_joints: names of the file's ``fixed`` joints (merged, so not in ``model``).
        roles: the link or joint playing each role (the ``<roles>`` mapping, else the
            default names).
    """

    path: Path
    root: str
    model: pin.Model
    link_joint: dict[str, int]
    link_placement: dict[str, np.ndarray]
    spheres: tuple[ContactSphere, ...]
    visuals: tuple[VisualShape, ...]
    fixed_joints: frozenset[str]
    roles: Roles
    digest: str = ""
    """SHA-256 (hex) of the URDF bytes the model was read from."""

    @functools.cached_property
    def data(self) -> pin.Data:
        """Scratch data of :attr:`model` for kinematic queries (posing, measuring)."""
        return self.model.createData()

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return float(pin.computeTotalMass(self.model))

    def check_roles(self) -> None:
        """Refuse an occupant without a link or joint for every role (one line, naming it).

        Raises:
            ModelError: naming the file, the first missing role, the name expected and the
                links (or joints) the file has.
        """
        joints = {*list(self.model.names)[1:], *self.fixed_joints} - {"root"}
        self.roles.check(self.path, self.link_joint, joints)

    def joint_id(self, link: str, purpose: str) -> int:
        """Return the joint carrying ``link``, or raise naming ``purpose`` and the links."""
        if link not in self.link_joint:
            raise ModelError(
                f"{self.path}: {purpose} needs a link named '{link}'; "
                f"the file has links {sorted(self.link_joint)}"
            )
        return self.link_joint[link]

    def spheres_on(self, links: tuple[str, ...]) -> tuple[ContactSphere, ...]:
        """Return the collision spheres that belong to any of ``links``."""
        return tuple(s for s in self.spheres if s.link in links)

    def contact_spheres(self, links: tuple[str, ...], purpose: str) -> tuple[ContactSphere, ...]:
        """Return the spheres on ``links``, each of which must exist and carry one.

        Raises:
            ModelError: a link is missing or has no collision sphere, named with ``purpose``.
        """
        for link in links:
            self.joint_id(link, purpose)
            if not self.spheres_on((link,)):
                raise ModelError(
                    f"{self.path}: {purpose} uses link '{link}', which has no collision "
                    f"sphere; links with spheres: {sorted({s.link for s in self.spheres})}"
                )
        return self.spheres_on(links)


MAX_MASS = 1000.0
"""Largest link mass [kg]."""
MAX_SPHERE_RADIUS = 0.5
"""Largest contact-sphere radius [m]: the widest body segment is about 0.5 m across."""
DEFAULT_RGBA = (0.8, 0.7, 0.6, 1.0)
"""Colour of a visual without an inline ``<material><color>``."""


def _fail(path: Path, what: str) -> ModelError:
    return ModelError(f"{path}: {what}")


def _se3(matrix: np.ndarray) -> pin.SE3:
    return pin.SE3(matrix[:3, :3].copy(), matrix[:3, 3].copy())


def _link_inertia(path: Path, link: Link) -> pin.Inertia:
    """Return the link's spatial inertia in the link frame, validated."""
    if link.inertial is None:
        raise _fail(path, f"link '{link.name}' has no <inertial> mass; every moving link needs one")
    mass = link.inertial.mass
    if not 0.0 < mass <= MAX_MASS:
        raise _fail(
            path, bad_value(f"link '{link.name}' mass", mass, f"a number in (0, {MAX_MASS:g}] [kg]")
        )
    origin = link.inertial.origin
    rotation = origin[:3, :3]
    inertia = rotation @ link.inertial.inertia @ rotation.T
    principal = np.linalg.eigvalsh(inertia)
    if principal[0] <= 0.0:
        raise _fail(
            path,
            f"link '{link.name}' inertia is not positive definite "
            f"(principal moments {np.round(principal, 6).tolist()} [kg m^2])",
        )
    if principal[0] + principal[1] < principal[2] * (1.0 - 1e-9):
        raise _fail(
            path,
            f"link '{link.name}' inertia violates the triangle inequality "
            f"(principal moments {np.round(principal, 6).tolist()} [kg m^2]: "
            "the two smaller must sum to at least the largest)",
        )
    return pin.Inertia(mass, origin[:3, 3].copy(), inertia)


def _check_tree(path: Path, robot: Robot) -> str:
    """Validate names and tree structure; return the root link name."""
    link_names = [link.name for link in robot.links]
    joint_names = [joint.name for joint in robot.joints]
    for kind, names in (("link", link_names), ("joint", joint_names)):
        seen: set[str] = set()
        for name in names:
            if name in seen:
                raise _fail(
                    path, bad_value(f"duplicate {kind} name", name, f"a name no other {kind} has")
                )
            seen.add(name)
    collision_names = [s.name for link in robot.links for s in link.spheres]
    dup = {n for n in collision_names if collision_names.count(n) > 1}
    if dup:
        raise _fail(
            path,
            bad_value("duplicate collision names", sorted(dup), "a name no other collision has"),
        )
    links = set(link_names)
    parent_of: dict[str, str] = {}
    for joint in robot.joints:
        if joint.type not in ALLOWED_TYPES:
            raise _fail(
                path,
                f"joint '{joint.name}' has type '{joint.type}'; "
                f"allowed: {', '.join(ALLOWED_TYPES)}",
            )
        for end in (joint.parent, joint.child):
            if end not in links:
                raise _fail(path, f"joint '{joint.name}' names unknown link '{end}'")
        if joint.child in parent_of:
            raise _fail(
                path,
                f"link '{joint.child}' is the child of two joints "
                f"('{parent_of[joint.child]}' and '{joint.name}'); the links must form a tree",
            )
        parent_of[joint.child] = joint.name
    roots = [name for name in link_names if name not in parent_of]
    if not roots:
        raise _fail(path, "the joints form a cycle: no link is without a parent")
    if len(roots) > 1:
        raise _fail(path, f"more than one root link {roots}: the links must form one tree")
    children: dict[str, list[str]] = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append(joint.child)
    reached, stack = set(), [roots[0]]
    while stack:
        link = stack.pop()
        reached.add(link)
        stack.extend(children.get(link, []))
    unreached = sorted(links - reached)
    if unreached:
        raise _fail(
            path, f"links {unreached} are not connected to the root '{roots[0]}' (cyclic joints)"
        )
    return roots[0]


def _joint_model(path: Path, joint: Joint) -> pin.JointModel:
    if joint.type == "spherical":
        return pin.JointModelSpherical()
    norm = np.linalg.norm(joint.axis)
    if norm < 1e-9:
        raise _fail(
            path, bad_value(f"joint '{joint.name}' axis", joint.axis.tolist(), "a non-zero vector")
        )
    return pin.JointModelRevoluteUnaligned(joint.axis / norm)


def _visual_shape(link: str, joint_id: int, pose: np.ndarray, visual: Visual) -> VisualShape:
    return VisualShape(
        link, joint_id, pose @ visual.origin, visual.kind, visual.size, visual.rgba or DEFAULT_RGBA
    )


def load_occupant(path: str | Path, floating: bool = True) -> Occupant:
    """Load and validate an occupant URDF.

    Args:
        path: URDF file following the conventions of ``urdf/README.md``.
        floating: give the root link a free-flyer joint ``root`` (an occupant); with
            ``False`` the root is welded to the vehicle (for fixtures and tests).

    Returns:
        The occupant with its Pinocchio model, contact spheres and visual shapes.

    Raises:
        ModelError: the file is missing, unreadable or breaks a convention.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: occupant URDF not found")
    robot = read_urdf(path)
    root = _check_tree(path, robot)
    tree = _TreeBuilder(path, robot, root)
    if floating:
        root_joint = tree.model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
        tree.attach(root, root_joint, np.eye(4), tree.model.addJointFrame(root_joint, 0))
    else:
        tree.attach(root, 0, np.eye(4), 0)
    tree.add_descendants(root)
    order = {link.name: i for i, link in enumerate(robot.links)}
    spheres = sorted(tree.spheres, key=lambda s: order[s.link])
    visuals = sorted(tree.visuals, key=lambda v: order[v.link])
    fixed = frozenset(j.name for j in robot.joints if j.type == "fixed")
    roles = declared_roles(path, robot.roles, tree.links, [j.name for j in robot.joints])
    return Occupant(
        path,
        root,
        tree.model,
        tree.link_joint,
        tree.link_placement,
        tuple(spheres),
        tuple(visuals),
        fixed,
        roles,
        robot.digest,
    )


class _TreeBuilder:
    """Builds the Pinocchio model of a checked URDF tree, link by link from the root.

    Moving joints become Pinocchio joints; a ``fixed`` joint's child is merged into its
    parent's joint (its inertia appended there, its frames placed by the joint origin).
    """

    def __init__(self, path: Path, robot: Robot, root: str) -> None:
        self.path, self.root = path, root
        self.links = {link.name: link for link in robot.links}
        self.joints_from: dict[str, list[Joint]] = {}
        for joint in robot.joints:
            self.joints_from.setdefault(joint.parent, []).append(joint)
        self.model = pin.Model()
        self.model.name = robot.name or path.stem
        self.link_joint: dict[str, int] = {}
        self.link_placement: dict[str, np.ndarray] = {}
        self.link_frame: dict[str, int] = {}
        self.spheres: list[ContactSphere] = []
        self.visuals: list[VisualShape] = []

    def attach(self, link_name: str, joint_id: int, pose: np.ndarray, parent_frame: int) -> None:
        """Put link ``link_name`` on joint ``joint_id`` at ``pose`` (4x4, joint frame)."""
        link = self.links[link_name]
        self.link_joint[link_name] = joint_id
        self.link_placement[link_name] = pose
        if link_name == self.root or link.inertial is not None:
            self.model.appendBodyToJoint(joint_id, _link_inertia(self.path, link), _se3(pose))
        self.link_frame[link_name] = self.model.addBodyFrame(
            link_name, joint_id, _se3(pose), parent_frame
        )
        for sphere in link.spheres:
            self._add_sphere(link_name, joint_id, pose, sphere)
        self.visuals.extend(_visual_shape(link_name, joint_id, pose, v) for v in link.visuals)

    def _add_sphere(self, link_name: str, joint_id: int, pose: np.ndarray, sphere: Sphere) -> None:
        """Add a contact sphere and its operational frame ``<link>/<sphere>``."""
        if not 0.0 < sphere.radius <= MAX_SPHERE_RADIUS:
            raise _fail(
                self.path,
                bad_value(
                    f"collision '{sphere.name}' (link '{link_name}') radius",
                    sphere.radius,
                    f"a number in (0, {MAX_SPHERE_RADIUS:g}] [m]",
                ),
            )
        centre = (pose @ sphere.origin)[:3, 3].copy()
        frame = pin.Frame(
            f"{link_name}/{sphere.name}",
            joint_id,
            self.link_frame[link_name],
            pin.SE3(np.eye(3), centre),
            pin.FrameType.OP_FRAME,
        )
        self.model.addFrame(frame)
        self.spheres.append(ContactSphere(sphere.name, link_name, joint_id, centre, sphere.radius))

    def add_descendants(self, root: str) -> None:
        """Attach every link below ``root``, depth first in file order."""
        pending = list(reversed(self.joints_from.get(root, [])))
        while pending:
            joint = pending.pop()
            parent = joint.parent
            pose = self.link_placement[parent] @ joint.origin
            if joint.type == "fixed":
                self.attach(joint.child, self.link_joint[parent], pose, self.link_frame[parent])
            else:
                if self.links[joint.child].inertial is None:
                    raise _fail(
                        self.path,
                        f"link '{joint.child}' has no <inertial> mass; moving links need one",
                    )
                jid = self.model.addJoint(
                    self.link_joint[parent], _joint_model(self.path, joint), _se3(pose), joint.name
                )
                self.attach(
                    joint.child,
                    jid,
                    np.eye(4),
                    self.model.addJointFrame(jid, self.link_frame[parent]),
                )
            pending.extend(reversed(self.joints_from.get(joint.child, [])))
