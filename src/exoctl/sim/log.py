"""The run log: every control sample, by channel, with units and frames; saved as HDF5."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from exoctl.files import replaced_atomically


@dataclass
class Channel:
    data: np.ndarray
    unit: str
    frame: str


#: A log attribute, one HDF5 attribute: a count, a time, a flag, a name or a list of names.
Attribute = bool | int | float | str | list[str]


def _number(attributes: dict[str, Attribute], name: str) -> float:
    """The numeric attribute `name` (0 when absent)."""
    value = attributes.get(name, 0)
    if not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"log attribute {name} is not a number: {value!r}")
    return float(value)


@dataclass
class Log:
    """Channels by name (e.g. "q", "sensors/handle_sensor/wrench_measured", "controller/S_qp")."""

    channels: dict[str, Channel]
    attributes: dict[str, Attribute] = field(default_factory=dict)

    @classmethod
    def from_simulation(cls, matrix: np.ndarray, layout, result) -> Log:
        channels = {}
        for name, offset, width, unit, frame in layout:
            block = matrix[:, offset : offset + width]
            channels[name] = Channel(
                block[:, 0].copy() if width == 1 else block.copy(), unit, frame
            )
        attributes: dict[str, Attribute] = {
            "steps": int(result.steps),
            "final_time_s": float(result.time),
            "wall_time_s": float(result.wall_seconds),
            "diverged": bool(result.diverged),
        }
        return cls(channels, attributes)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name].data

    def __contains__(self, name: str) -> bool:
        return name in self.channels

    @property
    def time(self) -> np.ndarray:
        return self["time"]

    @classmethod
    def joined(cls, parts: list[Log]) -> Log:
        """The logs `parts` (same channels) one after another, in one copy; the attributes of the
        last, with the steps and wall times summed."""
        first = parts[0]
        channels = {
            name: Channel(
                np.concatenate([part.channels[name].data for part in parts]), ch.unit, ch.frame
            )
            for name, ch in first.channels.items()
        }
        attributes = dict(parts[-1].attributes)
        attributes["steps"] = sum(int(_number(part.attributes, "steps")) for part in parts)
        attributes["wall_time_s"] = sum(
            float(_number(part.attributes, "wall_time_s")) for part in parts
        )
        return cls(channels, attributes)

    def save(self, path: str | Path, **attributes) -> Path:
        """Write an HDF5 file atomically: a temporary file in the same folder, then a rename."""
        import h5py

        path = Path(path)
        with replaced_atomically(path) as tmp, h5py.File(tmp, "w") as f:
            for key, value in {**self.attributes, **attributes}.items():
                f.attrs[key] = value
            for name, channel in self.channels.items():
                dataset = f.create_dataset(name, data=channel.data, compression="lzf")
                dataset.attrs["unit"] = channel.unit
                dataset.attrs["frame"] = channel.frame
        return path

    @classmethod
    def load(cls, path: str | Path) -> Log:
        import h5py

        channels = {}
        with h5py.File(path, "r") as f:
            attributes = dict(f.attrs)

            def visit(name, item):
                if isinstance(item, h5py.Dataset):
                    channels[name] = Channel(
                        item[()], str(item.attrs.get("unit", "")), str(item.attrs.get("frame", ""))
                    )

            f.visititems(visit)
        return cls(channels, attributes)
