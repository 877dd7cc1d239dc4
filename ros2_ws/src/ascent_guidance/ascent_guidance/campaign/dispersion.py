"""Dispersion model of the Monte Carlo campaigns: what is dispersed, how, and how a draw
becomes the inputs of one closed-loop flight (``ascent_guidance.runner.fly``).

Every dispersed quantity is a row of the table (:data:`DEFAULT_TABLE`), drawn per run from
its own child of ``numpy.random.SeedSequence([seed, run_id])`` (``spawn``, in table order),
so a run is reproducible from (seed, run_id) alone, whatever the worker count or the order
in which runs finish, and adding a row at the end of the table never changes the others.

Default magnitudes (1-sigma for ``normal``; the bounds for ``uniform``):

=======================  ========  =============  ==========================================
quantity                 dist.     parameters     acts on (truth model only)
=======================  ========  =============  ==========================================
thrust_factor            normal    1, 0.01        vacuum thrust of both engines (x base case)
isp_factor               normal    1, 0.003       both Isp (mass flow / factor)
initial_mass_factor      normal    1, 0.005       launch mass m0
ca_scale                 normal    1, 0.10        C_A of Eq. 46 (and its partials)
cn_scale                 normal    1, 0.10        C_N of Eq. 46 (and its partials)
wind_scale               uniform   0, 1.5         wind profile speed (x the base case's scale)
wind_direction_deg       uniform   0, 360         direction the wind blows from (CW from N)
density_scale            normal    1, 0.05        US76 density in q (Eq. 44)
nav_position_sigma_m     constant  10             navigation fix noise per axis [m]
nav_velocity_sigma_m_s   constant  0.1            navigation fix noise per axis [m/s]
nav_seed                 integer   0, 2^63 - 1    seed of the Navigator's noise generator
=======================  ========  =============  ==========================================

The wind profile is the base case's (KSC mean or shear); for a calm base case (1, 4) the KSC
mean profile is used (``DispersionModel.calm_wind_profile``). The guidance keeps the nominal
vehicle and its own environment (no wind); thrust, Isp, mass, aero and density dispersions go
through the :class:`vehicle_sim.cases.CaseConfig` dispersion hooks, navigation errors through
:class:`ascent_guidance.fsw.NavConfig`: the noisy truth sample is a position / velocity *fix*
that the navigation filter (``nav_filter='kalman'``, default; ``NavConfig.filter``) blends
with the accelerometer, as a launch vehicle's INS/GNSS navigation does; ``nav_filter='none'``
hands the noisy fix itself to guidance (the white-noise model of the first campaigns). A
disabled group (``thrust, isp, mass, aero, wind,
density, nav``) keeps its nominal value (the draw is still made, so the other groups do not
change).
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import CampaignError

__all__ = ["Dispersion", "DispersionModel", "DispersionDraw", "DEFAULT_TABLE", "GROUPS",
           "load_model"]

DISTRIBUTIONS = ("normal", "uniform", "constant", "integer")
GROUPS = ("thrust", "isp", "mass", "aero", "wind", "density", "nav")
SEED_MAX = 2**63 - 1


@dataclass(frozen=True)
class Dispersion:
    """One dispersed quantity: ``normal`` (a = mean, b = 1-sigma), ``uniform`` (a = low,
    b = high), ``constant`` (a = value) or ``integer`` (uniform integer in [a, b])."""

    name: str
    group: str
    distribution: str
    a: float
    b: float
    unit: str
    description: str
    nominal: float          # value when the group is disabled

    def __post_init__(self) -> None:
        where = f"dispersion {self.name}"
        if self.group not in GROUPS:
            raise CampaignError(f"{where}.group: {self.group!r} not one of {', '.join(GROUPS)}")
        if self.distribution not in DISTRIBUTIONS:
            raise CampaignError(f"{where}.distribution: {self.distribution!r} not one of "
                                f"{', '.join(DISTRIBUTIONS)}")
        for f in ("a", "b", "nominal"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise CampaignError(f"{where}.{f}: expected a finite number, got {v!r}")
        if self.distribution == "normal" and self.b < 0.0:
            raise CampaignError(f"{where}.sigma: {self.b!r} out of range [0, inf)")
        if self.distribution in ("uniform", "integer") and not self.a <= self.b:
            raise CampaignError(f"{where}: low {self.a!r} must not exceed high {self.b!r}")

    def sample(self, rng: np.random.Generator) -> float | int:
        if self.distribution == "normal":
            return float(rng.normal(self.a, self.b))
        if self.distribution == "uniform":
            return float(rng.uniform(self.a, self.b))
        if self.distribution == "integer":
            return int(rng.integers(int(self.a), int(self.b), endpoint=True))
        return float(self.a)

    def table_row(self) -> dict:
        p = {"normal": {"mean": self.a, "sigma": self.b},
             "uniform": {"low": self.a, "high": self.b},
             "constant": {"value": self.a},
             "integer": {"low": int(self.a), "high": int(self.b)}}[self.distribution]
        return {"name": self.name, "group": self.group, "distribution": self.distribution,
                "parameters": p, "unit": self.unit, "description": self.description}


DEFAULT_TABLE: tuple[Dispersion, ...] = (
    Dispersion("thrust_factor", "thrust", "normal", 1.0, 0.01, "-",
               "vacuum thrust of SSME and RL10s, multiplies the base case's thrust factor", 1.0),
    Dispersion("isp_factor", "isp", "normal", 1.0, 0.003, "-",
               "specific impulse of both engines (mass flow divided by it)", 1.0),
    Dispersion("initial_mass_factor", "mass", "normal", 1.0, 0.005, "-",
               "launch mass m0", 1.0),
    Dispersion("ca_scale", "aero", "normal", 1.0, 0.10, "-", "axial force coefficient C_A", 1.0),
    Dispersion("cn_scale", "aero", "normal", 1.0, 0.10, "-", "normal force coefficient C_N", 1.0),
    Dispersion("wind_scale", "wind", "uniform", 0.0, 1.5, "-",
               "wind profile speed, multiplies the base case's wind scale", 1.0),
    Dispersion("wind_direction_deg", "wind", "uniform", 0.0, 360.0, "deg",
               "direction the wind blows from, clockwise from north", 270.0),
    Dispersion("density_scale", "density", "normal", 1.0, 0.05, "-",
               "atmospheric density rho in the dynamic pressure", 1.0),
    Dispersion("nav_position_sigma_m", "nav", "constant", 10.0, 0.0, "m",
               "navigation position white noise, 1-sigma per axis", 0.0),
    Dispersion("nav_velocity_sigma_m_s", "nav", "constant", 0.1, 0.0, "m/s",
               "navigation velocity white noise, 1-sigma per axis", 0.0),
    Dispersion("nav_seed", "nav", "integer", 0, SEED_MAX, "-",
               "seed of the Navigator's noise generator", 0),
)


@dataclass(frozen=True)
class DispersionDraw:
    """The values of one run (name -> value), with the run's (seed, run_id)."""

    seed: int
    run_id: int
    values: dict


@dataclass(frozen=True)
class DispersionModel:
    """The dispersion table plus the groups switched off (see the module docstring)."""

    table: tuple[Dispersion, ...] = DEFAULT_TABLE
    disabled: tuple[str, ...] = ()
    calm_wind_profile: str = "ksc"
    nav_filter: str = "kalman"

    def __post_init__(self) -> None:
        names = [d.name for d in self.table]
        if names != [d.name for d in DEFAULT_TABLE]:
            raise CampaignError("dispersion table: expected the rows "
                                f"{', '.join(d.name for d in DEFAULT_TABLE)} in this order")
        for g in self.disabled:
            if g not in GROUPS:
                raise CampaignError(f"disable: {g!r} not one of {', '.join(GROUPS)}")
        object.__setattr__(self, "disabled", tuple(sorted(set(self.disabled))))
        if self.nav_filter not in ("kalman", "none"):
            raise CampaignError(f"nav_filter: {self.nav_filter!r} not one of kalman, none")
        if self.calm_wind_profile not in ("ksc", "shear"):
            raise CampaignError(f"calm_wind_profile: {self.calm_wind_profile!r} not one of "
                                "ksc, shear")

    def row(self, name: str) -> Dispersion:
        return next(d for d in self.table if d.name == name)

    def draw(self, seed: int, run_id: int) -> DispersionDraw:
        """The draw of run ``run_id``: row k from child k of SeedSequence([seed, run_id])."""
        for where, v, hi in (("seed", seed, SEED_MAX), ("run_id", run_id, 10**9)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v <= hi:
                raise CampaignError(f"{where}: {v!r} out of range [0, {hi}]")
        kids = np.random.SeedSequence([int(seed), int(run_id)]).spawn(len(self.table))
        values = {}
        for d, ss in zip(self.table, kids):
            v = d.sample(np.random.default_rng(ss))
            values[d.name] = d.nominal if d.group in self.disabled else v
        if "nav" in self.disabled:
            values["nav_seed"] = 0
        return DispersionDraw(int(seed), int(run_id), values)

    def flight_inputs(self, draw: DispersionDraw, base_case):
        """(CaseConfig, NavConfig) of the truth simulator and the Navigator for one draw."""
        from ..fsw import NavConfig
        v = draw.values
        b = base_case
        repl = {"thrust_factor": b.thrust_factor * v["thrust_factor"],
                "isp_factor": b.isp_factor * v["isp_factor"],
                "initial_mass_factor": b.initial_mass_factor * v["initial_mass_factor"],
                "ca_scale": b.ca_scale * v["ca_scale"],
                "cn_scale": b.cn_scale * v["cn_scale"],
                "density_scale": b.density_scale * v["density_scale"]}
        if "wind" not in self.disabled:
            kind = b.wind_kind if b.wind_kind != "none" else self.calm_wind_profile
            repl.update(wind_kind=kind, wind_scale=b.wind_scale * v["wind_scale"],
                        wind_direction_deg=v["wind_direction_deg"])
        case_cfg = dataclasses.replace(b, **repl)
        noisy = v["nav_position_sigma_m"] > 0.0 or v["nav_velocity_sigma_m_s"] > 0.0
        nav = NavConfig(position_sigma_m=v["nav_position_sigma_m"],
                        velocity_sigma_m_s=v["nav_velocity_sigma_m_s"], seed=int(v["nav_seed"]),
                        filter=self.nav_filter if noisy else "none")
        return case_cfg, nav

    def describe(self) -> dict:
        """The dispersion table for campaign.json."""
        return {"seeding": "row k drawn from SeedSequence([seed, run_id]).spawn(n_rows)[k]",
                "disabled_groups": list(self.disabled),
                "calm_wind_profile": self.calm_wind_profile,
                "nav_filter": self.nav_filter,
                "rows": [d.table_row() for d in self.table]}

    def fingerprint(self) -> str:
        """A canonical JSON string of the model (to recognise a campaign on resume)."""
        return json.dumps(self.describe(), sort_keys=True)


_PARAM_NAMES = {"normal": ("mean", "sigma"), "uniform": ("low", "high"),
                "constant": ("value",), "integer": ("low", "high")}


def model_from_mapping(doc: Any, disabled=(), source: str = "<dict>",
                       nav_filter: str = "kalman") -> DispersionModel:
    """A model whose rows are overridden by ``doc``: {name: {"distribution": ...,
    <parameters>}} with parameters mean/sigma (normal), low/high (uniform, integer) or value
    (constant). Unknown names or keys are refused with one line."""
    if not isinstance(doc, dict):
        raise CampaignError(f"{source}: expected a mapping of dispersion names")
    rows = {d.name: d for d in DEFAULT_TABLE}
    for name, spec in doc.items():
        if name not in rows:
            raise CampaignError(f"{source}: unknown dispersion {name!r} (allowed: "
                                f"{', '.join(rows)})")
        if not isinstance(spec, dict):
            raise CampaignError(f"{source}: {name}: expected a mapping")
        dist = spec.get("distribution", rows[name].distribution)
        if dist not in _PARAM_NAMES:
            raise CampaignError(f"{source}: {name}.distribution: {dist!r} not one of "
                                f"{', '.join(_PARAM_NAMES)}")
        keys = _PARAM_NAMES[dist]
        for k in spec:
            if k != "distribution" and k not in keys:
                raise CampaignError(f"{source}: {name}: unknown key {k!r} for a {dist} "
                                    f"distribution (allowed: {', '.join(keys)})")
        missing = [k for k in keys if k not in spec]
        if missing:
            raise CampaignError(f"{source}: {name}: missing {', '.join(missing)}")
        vals = [spec[k] for k in keys] + ([0.0] if len(keys) == 1 else [])
        for k, x in zip(keys, vals):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise CampaignError(f"{source}: {name}.{k}: expected a finite number")
        rows[name] = dataclasses.replace(rows[name], distribution=dist, a=vals[0], b=vals[1])
    return DispersionModel(tuple(rows[d.name] for d in DEFAULT_TABLE), tuple(disabled),
                           nav_filter=nav_filter)


def load_model(path: str | None = None, disabled=(), nav_filter: str = "kalman") -> DispersionModel:
    """The default model, or one overridden by the JSON file ``path``."""
    if path is None:
        return DispersionModel(DEFAULT_TABLE, tuple(disabled), nav_filter=nav_filter)
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except OSError as exc:
        raise CampaignError(f"dispersions: cannot read {path} ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise CampaignError(f"dispersions: {path} is not valid JSON (line {exc.lineno})") \
            from None
    return model_from_mapping(doc, disabled, source=path, nav_filter=nav_filter)
