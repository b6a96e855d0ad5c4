"""MuJoCo (MJCF) hands: the model compiled by MuJoCo itself (the optional extra ``mujoco``),
read into the tree pgr builds from a URDF, so both sources share one builder and its checks
(docs/guides/hands.md, "MJCF hands").

* The hand is the palm body's subtree. Each body is a link named as the body; its hinge and
  slide joints are joints (rotation about the joint's anchor, angles from the joint's
  reference ``ref``), with exact origin matrices (mm) from the compiled ``body_pos``/``body_quat``.
  A body with several joints, or a hinge off the body's origin, gets links ``BODY/JOINT`` between
  them; a body without joints hangs on a fixed joint ``BODY/fixed``.
* Motors are the actuators on the subtree: a joint actuator drives its joint (weight 1, the
  motor value is the joint value); an actuator on a fixed tendon drives the tendon's joints with
  weights its coefficients in mm (τ_j = c_j · f: S is how the tendon's force reaches the joints).
  A weight on a joint that follows another is carried to its leader.
* Couplings: ``equality joint`` with linear ``polycoef`` is a mimic (``q1 = y0 + a0 + a1 (q2 −
  x0)``); a fixed tendon without actuator, limited to a range at most ``COUPLING_RANGE`` wide,
  over two joints of which one has no actuator, holds its length at the middle of the range: the
  unactuated joint follows the other (the Shadow hand's distal joints). Wider limited tendons
  are joint-range limits pgr does not model. An ``equality tendon`` holding a fixed tendon of
  two joints at its length (``tendon1`` only) couples them the same way.
* Collision geoms (``contype`` or ``conaffinity`` set) become the links' collision shapes
  (``link_geometry: collision``): capsules, cylinders, spheres, boxes and the compiled meshes.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from . import core
from .errors import InputError

MM = 1000.0
COUPLING_RANGE = 0.002  # m: a limited, unactuated fixed tendon at most this wide couples its joints
MESH = "mjcf-mesh:"  # the collision-mesh "file" of a compiled mesh, by its name in the model


@dataclass
class MjcfTree:
    """What pgr takes from a compiled model: the palm's subtree as the core's tree dict (links
    with their collision shapes, joints with axes, limits and mimics), exact joint origins (mm),
    the motors and mesh vertices."""

    tree: core.TreeDict
    origins: list[tuple[str, np.ndarray]]
    motors: list[tuple[str, list[tuple[str, float]]]]
    meshes: list[tuple[str, np.ndarray]] = field(default_factory=list)
    bodies: list[str] = field(default_factory=list)
    passive: list[str] = field(default_factory=list)  # leader joints no actuator drives


def compile_model(path: str) -> Any:
    """The MjModel of the MJCF file `path`, compiled by MuJoCo (includes, defaults, compiler
    settings and mesh paths as MuJoCo resolves them); MuJoCo's refusal as one line."""
    try:
        import mujoco
    except ImportError:
        raise InputError(path, "an MJCF hand needs MuJoCo: install the extra, pip install 'pgr[mujoco]'") from None
    try:
        return mujoco.MjModel.from_xml_path(os.fspath(path))
    except Exception as e:  # mujoco raises ValueError with the compiler's message
        msg = "; ".join(line.strip() for line in str(e).splitlines() if line.strip())
        raise InputError(path, f"MuJoCo refuses the model: {msg}") from None


def _rot(quat: np.ndarray) -> np.ndarray:
    import mujoco

    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(quat, dtype=np.float64))
    return m.reshape(3, 3)


def _frame(r: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = r, t
    return out


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, dtype=np.float64), angle)
    return _rot(q)


def _rpy(r: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a rotation (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = float(np.arctan2(-r[2, 0], np.hypot(r[0, 0], r[1, 0])))
    return float(np.arctan2(r[2, 1], r[2, 2])), pitch, float(np.arctan2(r[1, 0], r[0, 0]))


def read(model: Any, palm: str, fail: Callable[[tuple, str], InputError], path: str) -> MjcfTree:
    """The tree of `model` below body `palm`; `fail(key, message)` locates a problem at a key of
    the hand file, a problem of the model names `path` and the element."""
    import mujoco

    obj = mujoco.mjtObj
    name = lambda kind, i: mujoco.mj_id2name(model, kind, i) or f"#{i}"  # noqa: E731
    bodies = [name(obj.mjOBJ_BODY, b) for b in range(model.nbody)]
    if palm not in bodies:
        few = ", ".join(bodies[1:5]) + (f", ... ({model.nbody - 1} in all)" if model.nbody > 5 else "")
        raise fail(("palm",), f"body '{palm}' is not in the model (bodies: {few})")
    p = bodies.index(palm)
    sub = [p]
    for b in range(p + 1, model.nbody):  # bodies are numbered parent before child
        if model.body_parentid[b] in sub:
            sub.append(b)
    inside = set(sub)
    jname = lambda j: name(obj.mjOBJ_JOINT, j)  # noqa: E731
    joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] in inside and model.jnt_bodyid[j] != p]
    kinds = {int(mujoco.mjtJoint.mjJNT_HINGE): "revolute", int(mujoco.mjtJoint.mjJNT_SLIDE): "prismatic"}
    for j in joints:
        if int(model.jnt_type[j]) not in kinds:
            kind = "free" if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE else "ball"
            raise InputError(
                path,
                f"joint '{jname(j)}': a {kind} joint inside the hand (below palm '{palm}'): "
                "pgr takes hinge and slide joints; move the palm below it or make it a hinge",
            )
    in_hand = set(joints)
    tname = lambda t: name(obj.mjOBJ_TENDON, t)  # noqa: E731

    def tendon_joints(t: int) -> Optional[list[tuple[int, float]]]:
        """A fixed tendon's (joint, coefficient) pairs; None for a spatial tendon."""
        adr, n = model.tendon_adr[t], model.tendon_num[t]
        if any(model.wrap_type[adr + i] != mujoco.mjtWrap.mjWRAP_JOINT for i in range(n)):
            return None
        return [(int(model.wrap_objid[adr + i]), float(model.wrap_prm[adr + i])) for i in range(n)]

    def hand_tendon(t: int, what: str) -> Optional[list[tuple[int, float]]]:
        """The joints of tendon `t` when they are in the hand; None when none is; refused when
        some are and others are not."""
        pairs = tendon_joints(t)
        if pairs is None:
            return None
        ins = [j in in_hand for j, _ in pairs]
        if not any(ins):
            return None
        if not all(ins):
            out = next(jname(j) for j, _ in pairs if j not in in_hand)
            raise InputError(path, f"tendon '{tname(t)}' ({what}) couples joint '{out}', which is outside the palm '{palm}''s subtree")
        return pairs

    # actuators: (name, [(joint, weight in hand units)])
    actuated: set[int] = set()
    motors: list[tuple[str, list[tuple[int, float]]]] = []
    for u in range(model.nu):
        trn, target = int(model.actuator_trntype[u]), int(model.actuator_trnid[u, 0])
        aname = name(obj.mjOBJ_ACTUATOR, u)
        if trn == mujoco.mjtTrn.mjTRN_JOINT and target in in_hand:
            motors.append((aname, [(target, 1.0)]))
            actuated.add(target)
        elif trn == mujoco.mjtTrn.mjTRN_TENDON:
            if tendon_joints(target) is None:
                sites = [
                    model.wrap_objid[model.tendon_adr[target] + i]
                    for i in range(model.tendon_num[target])
                    if model.wrap_type[model.tendon_adr[target] + i] == mujoco.mjtWrap.mjWRAP_SITE
                ]
                if any(model.site_bodyid[s] in inside for s in sites):
                    raise InputError(path, f"actuator '{aname}': drives spatial tendon '{tname(target)}'; pgr takes fixed tendons (joint couplings)")
                continue
            pairs = hand_tendon(target, f"of actuator '{aname}'")
            if pairs is not None:
                unit = lambda j: 1.0 if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else MM  # noqa: E731
                motors.append((aname, [(j, c * unit(j)) for j, c in pairs]))
                actuated.update(j for j, _ in pairs)
    # mimics: follower -> (leader, multiplier, offset) in MuJoCo units
    mimic: dict[int, tuple[int, float, float]] = {}
    pinned: list[tuple[str, list[tuple[int, float]], float]] = []  # tendon equalities: (name, joints, length)
    for e in range(model.neq):
        if not model.eq_active0[e]:
            continue
        ename = name(obj.mjOBJ_EQUALITY, e)
        a, b = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        if model.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT:
            if model.eq_type[e] in (mujoco.mjtEq.mjEQ_CONNECT, mujoco.mjtEq.mjEQ_WELD) and (a in inside or b in inside):
                raise InputError(
                    path,
                    f"equality '{ename}': a {'connect' if model.eq_type[e] == mujoco.mjtEq.mjEQ_CONNECT else 'weld'} "
                    "constraint inside the hand (a closed loop); pgr takes trees with joint equalities",
                )
            if model.eq_type[e] == mujoco.mjtEq.mjEQ_TENDON and any(hand_tendon(t, f"of equality '{ename}'") for t in (a, b) if t >= 0):
                pairs = hand_tendon(a, f"of equality '{ename}'") if a >= 0 else None
                if b >= 0 or pairs is None or len(pairs) != 2:
                    raise InputError(
                        path,
                        f"equality '{ename}': a tendon equality inside the hand that is not a fixed tendon of two joints held at "
                        "its length; pgr takes those (a coupling), joint equalities and coupling tendons",
                    )
                # tendon1 held at its length at qpos0 plus polycoef[0]: c_a q_a + c_b q_b = L0 + a0
                pinned.append((ename, pairs, float(model.tendon_length0[a] + model.eq_data[e][0])))
            continue
        if a not in in_hand:
            continue
        c = model.eq_data[e][:5]
        if b < 0 or b not in in_hand:
            raise InputError(
                path,
                f"equality '{ename}': joint '{jname(a)}' "
                + (
                    "is held at a value; give it in 'fixed' of the hand file instead"
                    if b < 0
                    else f"follows joint '{jname(b)}', which is outside the palm '{palm}''s subtree"
                ),
            )
        if np.any(c[2:] != 0):
            raise InputError(
                path,
                f"equality '{ename}': polycoef {' '.join(f'{v:g}' for v in c)} is not linear; pgr couples joints linearly "
                "(give the joint a coupling table in 'couplings' of the hand file and deactivate the equality)",
            )
        x0, y0 = model.qpos0[model.jnt_qposadr[b]], model.qpos0[model.jnt_qposadr[a]]
        mimic[a] = (b, float(c[1]), float(y0 + c[0] - c[1] * x0))
    # a tendon held at a length couples its two joints: the one that is neither driven nor already
    # a follower follows the other (resolved in passes, so chains of couplings resolve in order;
    # when both are free, the tendon's second joint follows its first)
    while pinned:
        progress = False
        for item in list(pinned):
            ename, pairs, length = item
            free = [(j, c) for j, c in pairs if j not in actuated and j not in mimic]
            if len(free) == 1 or (len(free) == 2 and item is pinned[0] and not progress):
                (f, cf) = free[-1] if len(free) == 2 else free[0]
                (l, cl) = next(x for x in pairs if x[0] != f)
                mimic[f] = (l, -cl / cf, length / cf)
                pinned.remove(item)
                progress = True
            elif not free:
                raise InputError(
                    path,
                    f"equality '{ename}': couples joints '{jname(pairs[0][0])}' and '{jname(pairs[1][0])}', which are both "
                    "driven or already follow other joints",
                )
        if not progress:
            break
    for t in range(model.ntendon):
        pairs = tendon_joints(t)
        if (
            pairs is None
            or not model.tendon_limited[t]
            or len(pairs) != 2
            or any(model.actuator_trntype[u] == mujoco.mjtTrn.mjTRN_TENDON and model.actuator_trnid[u, 0] == t for u in range(model.nu))
        ):
            continue
        lo, hi = model.tendon_range[t]
        if hi - lo > COUPLING_RANGE:
            continue
        pairs = hand_tendon(t, "a coupling") or []
        free = [(j, cj) for j, cj in pairs if j not in actuated and j not in mimic]
        if len(pairs) != 2 or len(free) != 1:
            continue
        (f, cf), (l, cl) = free[0], next(x for x in pairs if x[0] != free[0][0])
        mimic[f] = (l, -cl / cf, float((lo + hi) / 2 / cf))

    # motor weights on followers go to their leaders (a follower moves with its leader)
    def root(j: int) -> tuple[int, float]:
        ratio, seen = 1.0, 0
        while j in mimic and seen <= len(mimic):
            j, ratio, seen = mimic[j][0], ratio * mimic[j][1], seen + 1
        return j, ratio

    named_motors = []
    for m, weights in motors:
        total: dict[int, float] = {}
        for j, w in weights:
            r, ratio = root(j)
            total[r] = total.get(r, 0.0) + w * ratio
        named_motors.append((m, [(jname(j), w) for j, w in total.items()]))
    leaders = [j for j in joints if j not in mimic]
    driven = {j for _, ws in named_motors for j, _ in ws}
    passive = [jname(j) for j in leaders if jname(j) not in driven]
    return _write(model, sub, joints, mimic, named_motors, passive, bodies, kinds, jname)


def _write(
    model: Any, sub: list[int], joints: list[int], mimic: dict, motors: list, passive: list[str], bodies: list[str], kinds: dict, jname: Callable[[int], str]
) -> MjcfTree:
    """The tree dict, origins and meshes of the subtree `sub` (palm first)."""
    links: list[str] = []
    rows: list[tuple] = []  # the joint rows of the tree dict
    origins: list[tuple[str, np.ndarray]] = []
    meshes: dict[str, np.ndarray] = {}
    shapes: dict[str, list[tuple]] = {}
    inf = float("inf")
    for b in sub[1:]:
        parent = bodies[model.body_parentid[b]]
        here = bodies[b]
        frame = _frame(_rot(model.body_quat[b]), model.body_pos[b])
        mine = [j for j in joints if model.jnt_bodyid[j] == b]
        anchor = np.zeros(3)
        for k, j in enumerate(mine):
            axis, ref = model.jnt_axis[j], float(model.qpos0[model.jnt_qposadr[j]])
            kind = kinds[int(model.jnt_type[j])]
            if kind == "revolute":
                o = frame @ _frame(_axis_angle(axis, -ref), model.jnt_pos[j] - anchor)
                anchor = model.jnt_pos[j].copy()
            else:
                o = frame @ _frame(np.eye(3), -anchor - ref * axis)
                anchor = np.zeros(3)
            child = here if k == len(mine) - 1 and not anchor.any() else f"{here}/{jname(j)}"
            lo, hi = (float(v) for v in model.jnt_range[j]) if model.jnt_limited[j] else (-inf, inf)
            kind = "continuous" if kind == "revolute" and not model.jnt_limited[j] else kind
            follow = None
            if j in mimic:
                leader, a, off = mimic[j]
                follow = (jname(leader), float(a), float(off))
            rows.append((jname(j), kind, parent, child, [float(v) for v in axis], lo, hi, follow))
            origins.append((jname(j), _mm(o)))
            if child != here:
                links.append(child)
            parent, frame = child, np.eye(4)
        if not mine or anchor.any():
            rows.append((here + "/fixed", "fixed", parent, here, [1.0, 0.0, 0.0], 0.0, 0.0, None))
            origins.append((here + "/fixed", _mm(frame @ _frame(np.eye(3), -anchor))))
        links.append(here)
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b not in sub or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        shape = _geometry(model, g, meshes)
        if shape is not None:
            kind, sizes, mesh = shape
            xyz = [float(v) for v in model.geom_pos[g]]
            shapes.setdefault(bodies[b], []).append((kind, sizes, xyz, list(_rpy(_rot(model.geom_quat[g]))), mesh))
    tree: core.TreeDict = {"links": [(n, shapes.get(n, [])) for n in [bodies[sub[0]], *links]], "joints": rows}
    return MjcfTree(tree=tree, origins=origins, motors=motors, meshes=list(meshes.items()), bodies=[bodies[b] for b in sub], passive=passive)


def _mm(o: np.ndarray) -> np.ndarray:
    out = o.copy()
    out[:3, 3] *= MM
    return out


def _geometry(model: Any, g: int, meshes: dict[str, np.ndarray]) -> Optional[tuple[str, list[float], str]]:
    """A geom's shape in the tree dict's terms (kind, URDF sizes in m, mesh name); a mesh's
    vertices go to `meshes`. None: a geom with no link shape (plane, ellipsoid, height field)."""
    import mujoco

    t, s = int(model.geom_type[g]), [float(v) for v in model.geom_size[g]]
    G = mujoco.mjtGeom
    if t == G.mjGEOM_SPHERE:
        return "sphere", s[:1], ""
    if t in (G.mjGEOM_CAPSULE, G.mjGEOM_CYLINDER):
        return ("capsule" if t == G.mjGEOM_CAPSULE else "cylinder"), [s[0], 2 * s[1]], ""
    if t == G.mjGEOM_BOX:
        return "box", [2 * v for v in s], ""
    if t == G.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        key = MESH + (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_MESH, m) or f"#{m}")
        adr, n = model.mesh_vertadr[m], model.mesh_vertnum[m]
        meshes[key] = np.array(model.mesh_vert[adr : adr + n], dtype=np.float64)
        return "mesh", [], key
    return None
