"""Every threshold of segmentation steps 1-6 (paper II-C, II-D, Table I) as one config; loadable from TOML.

Each step's thresholds, with their derivations, live beside it: foreground_config (step 1),
initialisation_config (2), skin_config (3-4: skin map, fragments, Table I), separation_config (5),
trunk_config (6). They are re-exported here, where every caller imports them from.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path

from kinect_io.errors import InputError
from woz_console.perception.classification_config import read_toml_config
from woz_console.perception.foreground_config import FloorConfig, ForegroundConfig
from woz_console.perception.initialisation_config import InitialisationConfig
from woz_console.perception.separation_config import SeparationConfig
from woz_console.perception.skin_config import FragmentConfig, SkinConfig, TableIConfig
from woz_console.perception.trunk_config import TrunkConfig

__all__ = ["DEFAULT_SEGMENTATION_CONFIG", "FloorConfig", "ForegroundConfig", "FragmentConfig", "InitialisationConfig",
           "SegmentationConfig", "SeparationConfig", "SkinConfig", "TableIConfig", "TrunkConfig"]


@dataclass(frozen=True)
class SegmentationConfig:
    """All of segmentation steps 1-6. Load overrides with SegmentationConfig.from_toml(path)."""

    foreground: ForegroundConfig = field(default_factory=ForegroundConfig)
    floor: FloorConfig = field(default_factory=FloorConfig)
    initialisation: InitialisationConfig = field(default_factory=InitialisationConfig)
    skin: SkinConfig = field(default_factory=SkinConfig)
    table_i: TableIConfig = field(default_factory=TableIConfig)
    separation: SeparationConfig = field(default_factory=SeparationConfig)
    trunks: TrunkConfig = field(default_factory=TrunkConfig)
    fragments: FragmentConfig = field(default_factory=FragmentConfig)

    @classmethod
    def from_dict(cls, data: dict, *, origin: str = "segmentation config") -> "SegmentationConfig":
        """Sections [foreground], [floor], ... each overriding some fields; unknown names are errors."""
        if not isinstance(data, dict):
            raise InputError(f"{origin}: expected a table of sections")
        sections = {f.name: f for f in fields(cls)}
        kwargs = {}
        for name, values in data.items():
            if name not in sections:
                raise InputError(f"{origin}: unknown section [{name}]; expected one of {', '.join(sections)}")
            if not isinstance(values, dict):
                raise InputError(f"{origin}: [{name}] must be a table of fields")
            default = getattr(cls(), name)
            known = {f.name: f for f in fields(default)}
            for key, value in values.items():
                if key not in known:
                    raise InputError(f"{origin}: [{name}] unknown field {key!r}")
                expected = type(getattr(default, key))
                if expected is float and isinstance(value, int) and not isinstance(value, bool):
                    value = float(value)
                if not isinstance(value, expected) or isinstance(value, bool) != (expected is bool):
                    raise InputError(f"{origin}: [{name}] {key} must be {expected.__name__}, got {value!r}")
            kwargs[name] = replace(default, **values)
        return cls(**kwargs)

    @classmethod
    def from_toml(cls, path: str | Path) -> "SegmentationConfig":
        data = read_toml_config(path, "segmentation config")
        if "segmentation" in data and isinstance(data["segmentation"], dict):
            data = data["segmentation"]
        return cls.from_dict(data, origin=str(path))

    def to_dict(self) -> dict:
        return {f.name: {g.name: getattr(getattr(self, f.name), g.name)
                         for g in fields(getattr(self, f.name))}
                for f in fields(self) if is_dataclass(getattr(self, f.name))}


DEFAULT_SEGMENTATION_CONFIG = SegmentationConfig()
