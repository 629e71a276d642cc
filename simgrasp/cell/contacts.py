"""Who touches whom, and how hard: the contact reading shared by the arm cell and the floating hand.

Both sides of every contact are classified once per model into a *kind*
(other, table, robot, left finger, right finger, object) and, for objects,
an object index.  A contact side is a geom, or a flex (deformable objects,
whose contacts have ``geom = -1`` and ``flex >= 0``).  Normal forces come from
the constraint solver: with elliptic cones the first row of a contact's efc
block is its normal force, what ``mj_contactForce`` returns.

:class:`ContactMonitor` folds a step's contacts into per-trial statistics:

* ``robot_touch`` / ``table_touch``: a robot geom touched an object / the table;
  ``body_touch``: a robot geom other than the fingers' (the hand's housing, the arm) touched
  the object, so a report can tell a finger landing on a neighbour from the hand hitting it;
* ``peak_force``: per object, the largest summed normal force between it and
  any one other body (summing per body makes it independent of how many
  contact points MuJoCo uses for one face);
* ``squeeze``: per object, the smaller of the two fingers' summed normal forces on it
  (a squeeze needs both jaws), and its peak.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import cast

import mujoco
import numpy as np

OTHER, TABLE, ROBOT, LEFT, RIGHT, OBJECT = 0, 1, 2, 3, 4, 5
#: Contact-set plans kept per model (a few kB each).
PLAN_CACHE = 4096
#: Contact sets with more object-side rows than this are read with NumPy (bincount, fmax) instead
#: of a Python loop: a settled pile has hundreds of rows, a single object a handful.  Both add each
#: sum's terms in row order from 0.0, so they give the same bits (tests/test_cell_contacts.py).
VECTOR_ROWS = 16


class ContactTable:
    """Contact-side classification of one compiled model.

    ``object_bodies``: body id of each object (index = object index);
    ``object_flexes``: flex id of each object or -1 (rigid);
    ``left`` / ``right``: finger body ids; ``robot``: every body of the robot
    (fingers included); ``table_geoms``: geom ids of the table.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        object_bodies: Sequence[int] | np.ndarray,
        object_flexes: Sequence[int] | np.ndarray,
        left: int,
        right: int,
        robot: Iterable[int],
        table_geoms: Iterable[int],
    ) -> None:
        self.model = model
        self.n_obj = len(object_bodies)
        self.object_bodies = np.asarray(object_bodies, int)
        robot = set(int(b) for b in robot)
        body_obj = {int(b): i for i, b in enumerate(object_bodies)}
        ng = model.ngeom
        # one extra entry at the end: geom -1 (a flex side) indexes it, then is overwritten per contact
        kind = np.full(ng + 1, OTHER, np.int8)
        obj = np.full(ng + 1, -1, np.int32)
        body = np.append(model.geom_bodyid, -1).astype(np.int32)
        for g in range(ng):
            b = int(model.geom_bodyid[g])
            if b in body_obj:
                kind[g], obj[g] = OBJECT, body_obj[b]
            elif b == left:
                kind[g] = LEFT
            elif b == right:
                kind[g] = RIGHT
            elif b in robot:
                kind[g] = ROBOT
        for g in table_geoms:
            kind[int(g)] = TABLE
        self.geom_kind, self.geom_obj, self.geom_body = kind, obj, body
        self.flex_obj = np.full(max(model.nflex, 1), -1, np.int32)
        for i, f in enumerate(object_flexes):
            if f >= 0:
                self.flex_obj[f] = i
        self.has_flex = bool((np.asarray(object_flexes) >= 0).any())
        self.elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._f6 = np.zeros(6)
        #: contact set -> its :class:`_Plan`; a plan depends on the contact set alone, and a grasp goes
        #: back and forth between a few sets (a face's contact points flicker), trial after trial
        self.plans: dict[bytes, _Plan] = {}

    def sides(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(kind, object index, body) of both sides of every active contact, each (ncon, 2)."""
        con = data.contact
        g = con.geom
        kind, obj, body = self.geom_kind[g], self.geom_obj[g], self.geom_body[g]
        if self.has_flex:
            fl = con.flex
            isf = (g < 0) & (fl >= 0)
            if isf.any():
                o = self.flex_obj[fl[isf]]
                kind = kind.copy()
                obj = obj.copy()
                body = body.copy()
                kind[isf] = np.where(o >= 0, OBJECT, OTHER)
                obj[isf] = o
                body[isf] = np.where(o >= 0, self.object_bodies[np.maximum(o, 0)], -1)
        return kind, obj, body

    def normal_forces(self, data: mujoco.MjData, which: np.ndarray | None = None) -> np.ndarray:
        """Normal force (N) of every contact (0 for contacts without constraint rows)."""
        n = data.ncon
        if self.elliptic:
            adr = data.contact.efc_address
            return np.where(adr >= 0, data.efc_force[np.maximum(adr, 0)], 0.0)
        fn = np.zeros(n)
        for c in range(n) if which is None else np.flatnonzero(which):
            mujoco.mj_contactForce(self.model, data, int(c), self._f6)
            fn[c] = self._f6[0]
        return fn

    def touching_robot(self, data: mujoco.MjData) -> set[int]:
        """Indices of the objects in contact with the robot now."""
        if data.ncon == 0:
            return set()
        kind, obj, _ = self.sides(data)
        rob = (kind >= ROBOT) & (kind <= RIGHT)
        o = obj[:, ::-1]
        return set(o[rob & (o >= 0)].tolist())

    def finger_sides_on(self, data: mujoco.MjData, i: int) -> set[int]:
        """Which fingers ({LEFT, RIGHT}) touch object ``i`` now."""
        if data.ncon == 0:
            return set()
        kind, obj, _ = self.sides(data)
        o = obj[:, ::-1]
        fing = ((kind == LEFT) | (kind == RIGHT)) & (o == i)
        return set(kind[fing].tolist())

    def objects_touching(self, data: mujoco.MjData, i: int) -> set[int]:
        """Indices of the other objects in contact with object ``i`` now (VGN's packed-scene test)."""
        if data.ncon == 0:
            return set()
        kind, obj, _ = self.sides(data)
        both = (kind == OBJECT).all(axis=1) & (obj[:, 0] != obj[:, 1])
        pairs = obj[both & (obj == i).any(axis=1)]
        return set(pairs[pairs != i].tolist())


@dataclass
class _Plan:
    """What one set of contacts (same geoms and flexes, same order) means, computed once per set.

    MuJoCo's contact list stays the same for hundreds of steps at a time (an object resting, a
    squeeze building), so the per-step work is only reading the forces of these rows.  The rows are
    few (a handful of contacts), so they are plain Python lists: a loop over them costs less than the
    dozen NumPy calls a vectorised pass needs.
    """

    touch: np.ndarray  # object indices a robot geom touches
    body_touch: np.ndarray  # object indices a robot geom other than a finger's touches
    table: bool  # a robot geom touches the table
    rows: np.ndarray  # contact index of every (object side) row, in (contact, side) order
    obj: list  # object index of each row
    pair: list  # index of each row's (object, other body) pair
    pair_obj: list  # object index of each pair
    finger: list  # LEFT, RIGHT or another kind: the other side of each row
    # the same as arrays, for the NumPy pass (contact sets with many rows)
    pair_a: np.ndarray  # index of each row's pair
    pair_obj_a: np.ndarray  # object index of each pair
    left_rows: np.ndarray  # positions (in rows) of the rows the left finger is the other side of
    left_obj: np.ndarray  # their object indices
    right_rows: np.ndarray
    right_obj: np.ndarray


def _plan(table: ContactTable, data: mujoco.MjData) -> _Plan:
    kind, obj, body = table.sides(data)
    rob = (kind >= ROBOT) & (kind <= RIGHT)
    o = obj[:, ::-1]
    touch = np.unique(o[rob & (o >= 0)])
    body_touch = np.unique(o[(kind == ROBOT) & (o >= 0)])
    tab = bool((rob & (kind[:, ::-1] == TABLE)).any())
    flat = obj.ravel()
    sel = np.flatnonzero(flat >= 0)
    ob = body[:, ::-1].ravel()[sel]
    ok = kind[:, ::-1].ravel()[sel]
    ro = flat[sel]
    # (object, other body) pairs; each pair's force is summed over its rows in row order, the
    # order a bincount over (object, body) bins adds them in
    key = ro.astype(np.int64) * (table.model.nbody + 1) + (ob + 1)
    _, first, pair = np.unique(key, return_index=True, return_inverse=True)
    pair = pair.ravel()
    left, right = np.flatnonzero(ok == LEFT), np.flatnonzero(ok == RIGHT)
    return _Plan(
        touch,
        body_touch,
        tab,
        sel // 2,
        ro.tolist(),
        pair.tolist(),
        ro[first].tolist(),
        ok.tolist(),
        pair,
        ro[first],
        left,
        ro[left],
        right,
        ro[right],
    )


@dataclass
class ContactMonitor:
    """Per-trial contact statistics, filled by :meth:`update` after physics steps."""

    table: ContactTable
    robot_touch: np.ndarray = field(init=False)  # (n_obj,) a robot geom touched the object
    body_touch: np.ndarray = field(init=False)  # (n_obj,) a robot geom other than a finger's did
    table_touch: bool = False
    peak_force: np.ndarray = field(init=False)  # (n_obj,) max per-body summed normal force
    peak_squeeze: np.ndarray = field(init=False)  # (n_obj,) max of min(left, right)
    squeeze: np.ndarray = field(init=False)  # (n_obj,) current min(left, right)

    def __post_init__(self) -> None:
        n = self.table.n_obj
        self.robot_touch = np.zeros(n, bool)
        self.body_touch = np.zeros(n, bool)
        self.peak_force = np.zeros(n)
        self.peak_squeeze = np.zeros(n)
        self.squeeze = np.zeros(n)
        self._key: bytes | None = None  # the contact set self._p describes
        self._p: _Plan | None = None
        self._touched_key: bytes | None = None  # the last contact set whose touches were recorded
        # :meth:`record`'s steps not yet folded in: contact set -> (its plan, the rows' forces of each step)
        self._pending: dict[bytes, tuple[_Plan, list[np.ndarray]]] = {}
        self._rows: list[np.ndarray] | None = None  # the list of the current contact set in _pending
        self._last: tuple[_Plan, np.ndarray] | None = None  # the last recorded step (None: no object rows)
        self._key_rows: bytes | None = None  # the contact set of self._rows
        self._dirty = False  # steps recorded since the last flush

    def _current(self, data: mujoco.MjData, con=None) -> tuple[bytes, _Plan]:
        if con is None:
            con = data.contact
        key = con.geom.tobytes()
        if self.table.has_flex:
            key += con.flex.tobytes()
        if key != self._key:
            plans = self.table.plans
            p = plans.get(key)
            if p is None:
                if len(plans) >= PLAN_CACHE:
                    plans.clear()
                p = plans[key] = _plan(self.table, data)
            self._key, self._p = key, p
        # set with self._key, which a contact set's key only equals once a plan has been made for it
        return key, cast(_Plan, self._p)

    def _touches(self, key: bytes, p: _Plan) -> None:
        if key != self._touched_key:  # touches depend on the contact set only
            self._touched_key = key
            if len(p.touch):
                self.robot_touch[p.touch] = True
                if len(p.body_touch):
                    self.body_touch[p.body_touch] = True
            self.table_touch = self.table_touch or p.table

    def record(self, data: mujoco.MjData, collide: bool = True) -> None:
        """:meth:`update` with forces watched, folded later: this step's touches are noted and its rows'
        normal forces kept; :meth:`flush` folds the kept steps in, with the same bits as :meth:`update`
        after each step (a peak is a maximum over steps, so it does not depend on the order they are
        folded in; the current squeeze is the last step's).  Per step this costs a third of
        :meth:`update`, whose Python loop over the rows was a third of a candidate trial's CPU time.
        Until :meth:`flush`, only :meth:`squeeze_now` reads the current step."""
        t = self.table
        if not t.elliptic:  # (the forces of pyramidal cones need mj_contactForce per contact: at once)
            self.flush()
            self.update(data, collide, True)
            return
        self._dirty = True
        if data.ncon == 0:
            self._last = None
            return
        con = data.contact
        key, p = self._current(data, con)
        if collide:
            self._touches(key, p)
        if not len(p.rows):
            self._last = None
            return
        adr = con.efc_address[p.rows]
        ef = data.efc_force
        # (the built-in min of a short list costs a fifth of ndarray.min's call)
        if len(ef) and (min(adr.tolist()) if len(adr) <= VECTOR_ROWS else adr.min()) >= 0:
            f = ef[adr]
        else:  # a contact without constraint rows has no force (as in update)
            f = np.where(adr >= 0, ef[np.maximum(adr, 0)], 0.0) if len(ef) else np.zeros(len(adr))
        if self._rows is None or self._key_rows != key:
            entry = self._pending.get(key)
            if entry is None:
                entry = self._pending[key] = (p, [])
            self._rows, self._key_rows = entry[1], key
        self._rows.append(f)
        self._last = (p, f)

    def squeeze_now(self, i: int) -> float:
        """The squeeze on object ``i`` at the last step (:meth:`update`'s or :meth:`record`'s)."""
        if not self._dirty:
            return float(self.squeeze[i])
        if self._last is None:
            return 0.0
        p, f = self._last
        left = right = 0.0
        for j in np.flatnonzero(p.left_obj == i).tolist():
            left += float(f[p.left_rows[j]])
        for j in np.flatnonzero(p.right_obj == i).tolist():
            right += float(f[p.right_rows[j]])
        if len(p.rows) > VECTOR_ROWS:  # np.minimum, as _fold_arrays
            return float(np.minimum(left, right))
        return min(left, right)

    def flush(self) -> None:
        """Fold the steps :meth:`record` kept into the statistics (as :meth:`update` after each would have)."""
        if not self._dirty:
            return
        self._dirty = False
        n = self.table.n_obj
        peak, psq = self.peak_force, self.peak_squeeze
        for p, rows in self._pending.values():
            forces = np.array(rows)  # (steps, rows)
            steps = len(forces)
            # every sum adds its terms in row order from 0.0, as update's loop and bincount do
            tot = np.zeros((steps, len(p.pair_obj)))
            for j, pr in enumerate(p.pair):
                tot[:, pr] += forces[:, j]
            left, right = np.zeros((steps, n)), np.zeros((steps, n))
            for j, o in zip(p.left_rows.tolist(), p.left_obj.tolist()):
                left[:, o] += forces[:, j]
            for j, o in zip(p.right_rows.tolist(), p.right_obj.tolist()):
                right[:, o] += forces[:, j]
            # update's min(left, right) (NaN only from the right), or _fold_arrays' np.minimum
            sq = np.minimum(left, right) if len(p.rows) > VECTOR_ROWS else np.where(right < left, right, left)
            # a peak takes a value larger than itself, never NaN: the largest value that is not NaN
            for o, v in zip(p.pair_obj, np.fmax.reduce(tot, axis=0).tolist()):
                if v > peak[o]:
                    peak[o] = v
            v = np.fmax.reduce(sq, axis=0)
            np.copyto(psq, v, where=v > psq)
        self._pending.clear()
        self._rows = None
        if self._last is None:
            self.squeeze[:] = 0.0
        else:
            p, f = self._last
            lf = np.bincount(p.left_obj, weights=f[p.left_rows], minlength=n)
            rf = np.bincount(p.right_obj, weights=f[p.right_rows], minlength=n)
            if len(p.rows) > VECTOR_ROWS:
                np.minimum(lf, rf, out=self.squeeze)
            else:
                self.squeeze[:] = np.where(rf < lf, rf, lf)
        self._last = None

    def update(self, data: mujoco.MjData, collide: bool = True, watch: bool = True) -> None:
        """Fold this step's contacts in.  ``collide``: robot touches; ``watch``: forces."""
        self.flush()
        if data.ncon == 0:
            self.squeeze[:] = 0.0
            return
        con = data.contact  # each access builds the contact list's views: once a step
        key, p = self._current(data, con)
        if collide:
            self._touches(key, p)
        if not watch:
            return
        if not len(p.rows):
            self.squeeze[:] = 0.0
            return
        t = self.table
        if t.elliptic:
            adr = con.efc_address[p.rows]
            if len(p.rows) > VECTOR_ROWS:
                ef = data.efc_force
                self._fold_arrays(p, np.where(adr >= 0, ef[np.maximum(adr, 0)], 0.0) if len(ef) else np.zeros(len(adr)))
                return
            ef = data.efc_force
            f = [float(ef[a]) if a >= 0 else 0.0 for a in adr.tolist()]
        else:
            f = t.normal_forces(data, np.isin(np.arange(data.ncon), p.rows))[p.rows].tolist()
        tot = [0.0] * len(p.pair_obj)
        n = t.n_obj
        left, right = [0.0] * n, [0.0] * n
        for fr, pr, o, k in zip(f, p.pair, p.obj, p.finger):
            tot[pr] += fr
            if k == LEFT:
                left[o] += fr
            elif k == RIGHT:
                right[o] += fr
        peak = self.peak_force
        for o, v in zip(p.pair_obj, tot):
            if v > peak[o]:
                peak[o] = v
        sq, psq = self.squeeze, self.peak_squeeze
        for o in range(n):
            v = min(left[o], right[o])
            sq[o] = v
            if v > psq[o]:
                psq[o] = v

    def _fold_arrays(self, p: _Plan, f: np.ndarray) -> None:
        """The loop of :meth:`update` in NumPy: bincount adds each bin's terms in row order from 0.0 as
        the loop does; fmax keeps the old value against NaN as ``v > old`` does."""
        n = self.table.n_obj
        tot = np.bincount(p.pair_a, weights=f, minlength=len(p.pair_obj))
        np.fmax.at(self.peak_force, p.pair_obj_a, tot)
        left = np.bincount(p.left_obj, weights=f[p.left_rows], minlength=n)
        right = np.bincount(p.right_obj, weights=f[p.right_rows], minlength=n)
        np.minimum(left, right, out=self.squeeze)
        np.fmax(self.peak_squeeze, self.squeeze, out=self.peak_squeeze)


def hand_contacts(table: ContactTable, data: mujoco.MjData, target: int) -> tuple[set[int], bool, bool, bool]:
    """(fingers {LEFT, RIGHT} touching ``target``, robot touches another object, robot touches the table,
    any robot contact) now."""
    if data.ncon == 0:
        return set(), False, False, False
    kind, obj, _ = table.sides(data)
    rob = (kind >= ROBOT) & (kind <= RIGHT)
    if not rob.any():
        return set(), False, False, False
    o, ok = obj[:, ::-1], kind[:, ::-1]
    fingers = set(kind[rob & (o == target) & (kind >= LEFT)].tolist())
    other = bool((rob & (o >= 0) & (o != target)).any())
    tab = bool((rob & (ok == TABLE)).any())
    return fingers, other, tab, True
