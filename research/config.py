"""The one config system: typed dataclasses, loaded and validated with OmegaConf.

A run's config is the dataclass `Config` below, composed of one section per module
(scene, data, model, train, control, eval). Each section's dataclass lives beside the code it
configures. A config file (YAML) overrides any subset; a file may name other files under `base:`
that are merged first; command-line `dotted.key=value` overrides are merged last. A file may also
hold a `sweep:` mapping from point name to a list of dotted overrides (see `research.sweep`), with
`sweep_seeds:` (a list of seeds) repeating every point P at each seed k as P_s<k>, and a
`robustness:` mapping from condition name to levels (see `research.evaluate.robustness`).

Errors (a misspelt key, a wrong type, an out-of-range value) raise `ConfigError` naming the key,
before any work starts.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, Sequence

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from research._validate import ConfigError, require
from research.control.config import ControlConfig
from research.data.config import DataConfig, stream_batch_groups
from research.evaluate.config import EvalConfig
from research.model.config import ModelConfig
from research.sim.config import SceneConfig
from research.train.config import TrainConfig


@dataclass
class Config:
    """Everything one run needs. `seed` is split into named streams by `research.seeding`."""

    name: str = "default"
    seed: int = 0
    run_root: str = "runs"  # run directories go to <run_root>/<name>/
    results_dir: str = ""  # folder of committed tables and figures; empty: results/<name> (ablations: results/ablations)
    scene: SceneConfig = field(default_factory=SceneConfig)
    data: DataConfig = field(default_factory=DataConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)

    def __post_init__(self) -> None:
        require(bool(self.name) and "/" not in self.name, "name", f"must be a non-empty file name, got {self.name!r}")
        require(self.seed >= 0, "seed", f"must be >= 0, got {self.seed}")
        if self.train.source == "online":
            require(self.data.pipeline == "device", "data.pipeline",
                    "train.source=online draws its groups from the device executor: set data.pipeline=device "
                    "(and data.renderer=warp)")
            stream = stream_batch_groups(self.data, self.train.online)
            for key in ("buffer_groups", "epoch_groups"):
                value = getattr(self.train.online, key)
                require(value % stream == 0, f"train.online.{key}",
                        f"must be a whole number of the stream's batch_groups ({stream}: train.online.batch_groups, "
                        f"or data.batch_groups where that is 0), got {value}")
        _require_finite(self)


def _require_finite(section: Any, prefix: str = "") -> None:
    """Every number of the config is finite: no entry means 'unbounded' by inf, and NaN or inf where a length,
    rate or weight is meant would pass a range check (inf > 0) and fail later or quietly change the result."""
    for f in fields(section):
        value, key = getattr(section, f.name), f"{prefix}{f.name}"
        if is_dataclass(value):
            _require_finite(value, f"{key}.")
        for number in value if isinstance(value, list) else [value]:
            require(not isinstance(number, float) or math.isfinite(number), key, f"must be finite, got {value}")


RESERVED_FILE_KEYS = ("base", "sweep", "sweep_seeds", "robustness")  # robustness: research.evaluate.robustness.read_suite


def _read_file(path: pathlib.Path, seen: tuple[pathlib.Path, ...] = ()) -> DictConfig:
    """Read one YAML config file with its `base:` files merged underneath; drop reserved keys."""
    path = path.resolve()
    if path.is_dir():
        raise ConfigError(f"config file {path} is a directory: give a YAML file (e.g. configs/cpu_default.yaml)")
    if not path.is_file():
        hint = "" if path.suffix in (".yaml", ".yml") else " (an override must look like dotted.key=value)"
        raise ConfigError(f"config file not found: {path}{hint}")
    if path in seen:
        raise ConfigError(f"config file includes itself through 'base': {path}")
    try:
        raw = OmegaConf.load(path)
    except Exception as err:  # yaml errors carry the line
        raise ConfigError(f"config file {path} is not valid YAML: {err}") from err
    if not isinstance(raw, DictConfig):
        raise ConfigError(f"config file {path} must hold a mapping at top level")
    bases = raw.get("base", [])
    bases = [bases] if isinstance(bases, str) else bases
    if not (isinstance(bases, (list, ListConfig)) and all(isinstance(b, str) for b in bases)):
        raise ConfigError(f"'base' in {path} must be a file name or a list of file names, got {bases!r}")
    merged = OmegaConf.create()
    for base in bases:
        merged = OmegaConf.merge(merged, _read_file((path.parent / base), seen + (path,)))
    body = OmegaConf.masked_copy(raw, [k for k in raw.keys() if k not in RESERVED_FILE_KEYS])
    return OmegaConf.merge(merged, body)


def read_sweep(path: str | pathlib.Path) -> dict[str, list[str]]:
    """The `sweep:` mapping of a config file (point name -> dotted overrides), then for each seed k of its
    `sweep_seeds:` every point again as P_s<k> with `seed=k` first; {} if it has none."""
    raw = OmegaConf.load(pathlib.Path(path))
    sweep = raw.get("sweep") if isinstance(raw, DictConfig) else None
    if sweep is None:
        return {}
    if not isinstance(sweep, DictConfig):
        raise ConfigError(f"'sweep' in {path} must map point names to lists of overrides")
    points = OmegaConf.to_container(sweep)
    for point, overrides in points.items():
        if not isinstance(overrides, list) or not all(isinstance(o, str) and "=" in o for o in overrides):
            raise ConfigError(f"sweep point '{point}' in {path} must be a list of 'key=value' strings")
    seeds = raw.get("sweep_seeds", [])
    seeds = OmegaConf.to_container(seeds) if isinstance(seeds, ListConfig) else seeds
    if not isinstance(seeds, list) or not all(isinstance(k, int) and not isinstance(k, bool) for k in seeds):
        raise ConfigError(f"'sweep_seeds' in {path} must be a list of integer seeds, got {seeds!r}")
    repeated = {f"{point}_s{k}": [f"seed={k}", *overrides] for k in seeds for point, overrides in points.items()}
    clash = sorted(repeated.keys() & points.keys())
    if clash:
        raise ConfigError(f"sweep points {clash} in {path} are also named by 'sweep_seeds': rename them")
    return {**points, **repeated}


def _omegaconf_error(err: OmegaConfBaseException) -> ConfigError:
    """OmegaConf's message, first line only, under the key it names."""
    key = getattr(err, "full_key", None) or "?"
    return ConfigError(f"config key '{key}': {str(err).splitlines()[0]}")


def load_config(path: str | pathlib.Path | None = None, overrides: Sequence[str] = ()) -> Config:
    """Defaults <- config file (with its bases) <- dotted overrides; typed and validated.

    Raises `ConfigError` naming the offending key for unknown keys, wrong types and bad values.
    """
    schema = OmegaConf.structured(Config)
    layers: list[Any] = [schema]
    if path is not None:
        layers.append(_read_file(pathlib.Path(path)))
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"override {item!r} must look like dotted.key=value")
        key = item.split("=", 1)[0].strip()
        if isinstance(OmegaConf.select(schema, key, default=None), DictConfig):
            raise ConfigError(f"config key '{key}': a section, not a value: set its entries ({key}.<entry>=...)")
    try:
        if overrides:
            layers.append(OmegaConf.from_dotlist(list(overrides)))
        merged = OmegaConf.merge(*layers)
        config = OmegaConf.to_object(merged)
    except OmegaConfBaseException as err:
        raise _omegaconf_error(err) from None
    assert isinstance(config, Config)
    return config


def to_yaml(config: Config) -> str:
    """The resolved config as YAML, loadable again with `load_config`."""
    return OmegaConf.to_yaml(OmegaConf.structured(config))


def replace(config: Config, overrides: Sequence[str]) -> Config:
    """A copy of `config` with dotted overrides applied (validated like `load_config`)."""
    base = OmegaConf.structured(config)
    try:
        merged = OmegaConf.merge(base, OmegaConf.from_dotlist(list(overrides)))
        out = OmegaConf.to_object(merged)
    except OmegaConfBaseException as err:
        raise _omegaconf_error(err) from None
    return out
