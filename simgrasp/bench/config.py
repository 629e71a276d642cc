"""A run's settings as types: :class:`RunConfig` (config.json ``run``) and :class:`TrialContext` (a worker's part).

``RunConfig`` is everything that decides a run's results: the generic settings (policy, objects, width,
seed, physics and sensor) and the protocol's own (``params``: the protocol's frozen
:class:`ProtocolParams`, e.g. trials and mu of ``single``).  It is built once from the command line
(:func:`simgrasp.commands.bench.build`), written once to ``config.json`` (``run``:
:meth:`RunConfig.to_dict`) and read back from it by a resume, a replay and a report
(:func:`simgrasp.bench.protocols.run_config`, which picks the protocol's params).  The JSON is the one
the bench always wrote, protocol keys beside the generic ones: a key a run did not have (a config made
before ``grasp_force``, ``sensor`` or ``max_candidates`` were recorded, the ``mu`` of a mu sweep, the
``trials`` of a clutter run) stays absent, so an old folder reads back to the dict it holds (and
resumes) and a new run writes the keys it always wrote (``tests/test_bench_config.py`` and
``tests/test_protocol_registry.py`` round-trip every committed config).

``TrialContext`` is the part a worker needs to build its policy, objects and
cells; it travels in ``TrialSpec.params["context"]`` as a dict
(:meth:`TrialContext.to_dict`), since the runner sends specs to other processes
and Ray writes pictures back through the ``context.pictures_dir`` key.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, fields, replace
from typing import TYPE_CHECKING, Any, TypeVar

from simgrasp import embodiments
from simgrasp.errors import SimgraspError
from simgrasp.policies.registry import PolicySpec

if TYPE_CHECKING:  # the sensors import OpenCV: only a worker, not `simgrasp --help`, needs them
    from simgrasp.sensors import SensorModel

#: Share of trials whose observation and grasp are kept for pictures (successes, failures).
PICTURE_RATE_SUCCESS = 0.04
PICTURE_RATE_FAILURE = 0.30

#: Keys of ``run`` that only newer runs have: absent, not null, when unset.
_OPTIONAL = ("grasp_force", "sensor", "max_candidates", "grasp_depth", "clearance", "embodiment", "close")

_P = TypeVar("_P", bound="ProtocolParams")


@dataclass(frozen=True)
class ProtocolParams:
    """A protocol's own settings (its frozen ``Params``: trials, episodes, mu values...), beside the generic ones.

    A subclass is a frozen dataclass of its fields.  In config.json they sit in ``run`` next to the
    generic keys, as they always did (so every folder simgrasp wrote reads back to the dict it holds, and
    resumes): a field that is None is left out, a bool only written when True (a setting recorded only when
    on), a tuple written as a list.  A field without a default is one every run of the protocol recorded.
    """

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None or v is False:
                continue
            d[f.name] = list(v) if isinstance(v, tuple) else v
        return d

    @classmethod
    def from_dict(cls: type[_P], d: dict[str, Any]) -> _P:
        """This protocol's fields of a config.json ``run`` (a key absent there: the field's default)."""
        kw: dict[str, Any] = {}
        for f in fields(cls):
            if d.get(f.name) is None:
                if f.default is MISSING:
                    raise SimgraspError(
                        f"config.json 'run' is not a simgrasp {d.get('protocol')} run config (missing {f.name!r})"
                    )
                continue
            v = d[f.name]
            kw[f.name] = tuple(v) if isinstance(v, list) else bool(v) if isinstance(f.default, bool) else v
        return cls(**kw)

    def worker(self) -> dict[str, Any]:
        """The :class:`TrialContext` settings these params decide (``mu``: the closing ratio of the run's first
        context; a protocol with several, as the mu sweep, makes one context per value)."""
        raise NotImplementedError


@dataclass(frozen=True)
class RunConfig:
    """config.json ``run``: the protocol, every generic setting that determines its results, and the protocol's
    own (``params``, :class:`ProtocolParams`).

    ``sensor`` is the sensor model as recorded (names and every parameter,
    :meth:`simgrasp.sensors.SensorModel.to_dict`): a run compares the recorded
    parameters, so a changed camera preset never resumes an old run; the model
    itself is :attr:`sensor_model`.  ``objects_sha256``: the digest of an
    ``--objects`` folder (None for a named set).
    """

    protocol: str
    policy: PolicySpec
    objects: str
    object_names: tuple[str, ...]
    width: str
    seed: int
    params: ProtocolParams
    objects_sha256: str | None = None
    picture_rate_success: float = PICTURE_RATE_SUCCESS
    picture_rate_failure: float = PICTURE_RATE_FAILURE
    #: None in runs made before these were recorded (their defaults applied then and apply now).
    grasp_force: float | None = None
    sensor: dict[str, Any] | None = None
    max_candidates: int | None = None
    #: How deep an image policy's grasp goes below the seen top (simgrasp.grasp.world.GRASP_DEPTH, by
    #: its rule tcp_depth); None in runs made before it was recorded, whose image grasps went 20 mm deep.
    grasp_depth: float | None = None
    #: ``--check-fingers`` (simgrasp.grasp.clearance: grasps whose fingers or housing would land on the
    #: observed surface are tried last); recorded only when on.
    check_fingers: bool = False
    #: The check's settings (simgrasp.grasp.clearance.ClearanceConfig) when it is on: a run made with
    #: other ones is another run, refused on resume; None in runs made before the housing was checked.
    clearance: dict[str, Any] | None = None
    #: ``--embodiment`` (simgrasp.embodiments); recorded when it is not the default, so the configs of
    #: runs of the default embodiment (every run made before there was a choice) stay as they were.
    embodiment: str | None = None
    #: ``--close`` (simgrasp.closing.close_setting): recorded when it is not the default (position), so the
    #: configs of every run made before there was a choice stay as they were, and resume.
    close: dict[str, Any] | None = None
    #: ``--contact-exclusions`` (the robot's body pairs that can never touch are not collision-checked,
    #: simgrasp.reach; changes no result; off by default); recorded only when on, so the configs of runs
    #: without it stay as they were.
    contact_exclusions: bool = False

    @property
    def embodiment_name(self) -> str:
        return self.embodiment or embodiments.DEFAULT

    def to_dict(self) -> dict[str, Any]:
        """The JSON of config.json ``run``: the generic keys and the protocol's, side by side."""
        d: dict[str, Any] = {
            "protocol": self.protocol,
            "policy": self.policy.to_dict(),
            "objects": self.objects,
            "object_names": list(self.object_names),
            "objects_sha256": self.objects_sha256,
            "width": self.width,
            "seed": self.seed,
            "picture_rate_success": self.picture_rate_success,
            "picture_rate_failure": self.picture_rate_failure,
        }
        d.update(self.params.to_dict())
        for k in _OPTIONAL:
            v = getattr(self, k)
            if v is not None:
                d[k] = v
        if self.check_fingers:
            d["check_fingers"] = True
        if self.contact_exclusions:
            d["contact_exclusions"] = True
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any], params: type[ProtocolParams]) -> RunConfig:
        """A config.json ``run`` whose protocol's params are ``params`` (the protocol registry's
        :func:`simgrasp.bench.protocols.run_config` picks them); one-line error when it is not one."""
        try:
            kw: dict[str, Any] = {k: d[k] for k in ("protocol", "objects", "width", "seed")}
            kw["policy"] = PolicySpec.from_dict(d["policy"])
            kw["object_names"] = tuple(d["object_names"])
        except (KeyError, TypeError) as exc:
            raise SimgraspError(f"config.json 'run' is not a simgrasp run config (missing or bad {exc})") from None
        for k in ("objects_sha256", "picture_rate_success", "picture_rate_failure", *_OPTIONAL):
            if d.get(k) is not None:
                kw[k] = d[k]
        kw["check_fingers"] = bool(d.get("check_fingers", False))
        kw["contact_exclusions"] = bool(d.get("contact_exclusions", False))
        return cls(params=params.from_dict(d), **kw)

    @property
    def sensor_model(self) -> SensorModel:
        """The run's sensor model (a run config without one: the default, as when that run was made)."""
        from simgrasp.sensors import SensorModel  # lazy: see TYPE_CHECKING

        return SensorModel.from_dict(self.sensor)

    def context(
        self,
        pictures_dir: str | None = None,
        policy_source: dict[str, Any] | None = None,
        film_states_dir: str | None = None,
    ) -> TrialContext:
        """What a worker needs of this run (``pictures_dir``: where it keeps observation pictures, or none;
        ``policy_source``: a user policy's code as snapshotted at run start, which every worker runs;
        ``film_states_dir``: where each trial keeps the states of its film, or none)."""
        return TrialContext(
            policy=self.policy,
            objects=self.objects,
            width=self.width,
            grasp_force=self.grasp_force,
            sensor=self.sensor,
            max_candidates=self.max_candidates,
            pictures_dir=pictures_dir,
            picture_rate_success=self.picture_rate_success,
            picture_rate_failure=self.picture_rate_failure,
            check_fingers=self.check_fingers,
            clearance=self.clearance,
            policy_source=policy_source,
            embodiment=self.embodiment,
            close=self.close,
            film_states_dir=film_states_dir,
            contact_exclusions=self.contact_exclusions,
            **self.params.worker(),
        )


@dataclass(frozen=True)
class TrialContext:
    """The policy, objects and physics settings of a worker (one per run, one per mu of a sweep)."""

    policy: PolicySpec
    objects: str
    width: str
    mu: float
    grasp_force: float | None = None
    sensor: dict[str, Any] | None = None
    max_candidates: int | None = None
    pictures_dir: str | None = None
    picture_rate_success: float = PICTURE_RATE_SUCCESS
    picture_rate_failure: float = PICTURE_RATE_FAILURE
    suppress_failed: bool = False
    sleep: bool = False
    check_fingers: bool = False
    clearance: dict[str, Any] | None = None
    #: A user policy's code, snapshotted when the run started (simgrasp.plugin_source): every worker, a
    #: replacement for a dead one too, runs it, never the files as they are now.  None: load from disk.
    policy_source: dict[str, Any] | None = None
    #: The robot (None: :data:`simgrasp.embodiments.DEFAULT`).
    embodiment: str | None = None
    #: How the hand closes (simgrasp.closing.close_setting; None: position).
    close: dict[str, Any] | None = None
    #: Where each trial keeps the states its film needs (simgrasp.bench.film_states); None: nowhere.
    film_states_dir: str | None = None
    #: The cell's contact exclusions (:attr:`RunConfig.contact_exclusions`).
    contact_exclusions: bool = False

    @property
    def embodiment_name(self) -> str:
        return self.embodiment or embodiments.DEFAULT

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "policy": self.policy.to_dict(),
            "objects": self.objects,
            "mu": self.mu,
            "width": self.width,
            "grasp_force": self.grasp_force,
            "sensor": self.sensor,
            "max_candidates": self.max_candidates,
            "pictures_dir": self.pictures_dir,
            "picture_rate_success": self.picture_rate_success,
            "picture_rate_failure": self.picture_rate_failure,
        }
        if self.suppress_failed:
            d["suppress_failed"] = True
        if self.sleep:
            d["sleep"] = True
        if self.check_fingers:
            d["check_fingers"] = True
        if self.clearance is not None:
            d["clearance"] = self.clearance
        if self.policy_source is not None:
            d["policy_source"] = self.policy_source
        if self.embodiment is not None:
            d["embodiment"] = self.embodiment
        if self.close is not None:
            d["close"] = self.close
        if self.film_states_dir is not None:  # only when recording: other contexts stay as they were
            d["film_states_dir"] = self.film_states_dir
        if self.contact_exclusions:
            d["contact_exclusions"] = True
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrialContext:
        kw = {k: d[k] for k in ("objects", "width", "mu")}
        for k in (
            "grasp_force",
            "sensor",
            "max_candidates",
            "pictures_dir",
            "picture_rate_success",
            "picture_rate_failure",
        ):
            if d.get(k) is not None:
                kw[k] = d[k]
        return cls(
            policy=PolicySpec.from_dict(d["policy"]),
            suppress_failed=bool(d.get("suppress_failed")),
            sleep=bool(d.get("sleep")),
            check_fingers=bool(d.get("check_fingers")),
            clearance=d.get("clearance"),
            policy_source=d.get("policy_source"),
            embodiment=d.get("embodiment"),
            close=d.get("close"),
            film_states_dir=d.get("film_states_dir"),
            contact_exclusions=bool(d.get("contact_exclusions")),
            **kw,
        )

    def with_mu(self, mu: float) -> TrialContext:
        return replace(self, mu=mu)

    @property
    def force(self) -> float:
        """The gripper's grasp force (N); a run config from before it was recorded used the hand's default."""
        if self.grasp_force is not None:
            return float(self.grasp_force)
        return embodiments.get(self.embodiment_name).hand.default_force

    @property
    def candidates(self) -> int:
        """How many of the policy's grasps may be tried in order; a run config from before the setting
        existed executed only the first."""
        return int(self.max_candidates if self.max_candidates is not None else 1)

    @property
    def sensor_model(self) -> SensorModel:
        from simgrasp.sensors import SensorModel  # lazy: see TYPE_CHECKING

        return SensorModel.from_dict(self.sensor)
