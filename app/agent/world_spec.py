"""The `world` section of a grid scenario (pydantic), turned into the simulator's config.

```json
"world": {
  "map": "fig-4-17",                  // a map in app/scenarios/maps, or the map text itself
  "placement": "random",              // "map": objects where the map marks them; "random": by seed
  "objects": [
    {"id": "kitchen", "name": "Kitchen", "kind": "oven", "marker": "8", "portable": false,
     "region": [1, 1, 9, 8], "tag": { ... figure 3-3 ... }},
    {"id": "sugar", "name": "Sugar", "kind": "ingredient", "marker": "4", "tag": { ... }}
  ],
  "sense_radius": 1, "tag_radius": 1, "near_radius": 1,
  "require_approval": false,          // new goals wait for a person's approval (§3.4)
  "max_tag_bytes": 4096,              // what a tag may hold (§1.3.2)
  "objective": ["Bake Cake"]          // goals that count as success (default: all but Explore)
}
```

Tags are kept as raw data here: the wireless tag manager validates them when the robot
reads them, so a broken tag is found (and survived) at run time, as on a real robot.
"""

from __future__ import annotations

from importlib import resources
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from app.sim.grid import Cell, parse_map
from app.sim.world import ObjectSpec, WorldConfig

_MAPS = "maps"


class ObjectEntry(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str = Field(min_length=1, max_length=64)
    name: str = Field(min_length=1, max_length=100, description="name used in propositions")
    kind: str = "object"
    marker: str | None = Field(None, min_length=1, max_length=1)
    cell: tuple[int, int] | None = None
    portable: bool = True
    place: Literal["world", "map", "random"] = Field(
        "world", description="'world': follow the world's placement setting"
    )
    region: tuple[int, int, int, int] | None = None
    tag: Any = None


class WorldSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    map: str = Field(min_length=1)
    placement: Literal["map", "random"] = "map"
    objects: list[ObjectEntry] = Field(default_factory=list)
    robot: tuple[int, int] | None = None
    sense_radius: int = Field(1, ge=1, le=5)
    tag_radius: int = Field(1, ge=0, le=10)
    near_radius: int = Field(1, ge=1, le=5)
    spacing: int = Field(2, ge=1, le=5)
    require_approval: bool = False
    max_tag_bytes: int = Field(4096, ge=64, le=1_000_000)
    objective: list[str] | None = None

    @model_validator(mode="after")
    def _unique_ids(self) -> WorldSpec:
        ids = [o.id for o in self.objects]
        if len(set(ids)) != len(ids):
            raise ValueError(
                f"duplicate object ids: {sorted({i for i in ids if ids.count(i) > 1})}"
            )
        return self

    def map_text(self) -> str:
        """The map's text: a built-in map by name, or the text given inline."""
        if "\n" in self.map:
            return self.map
        folder = resources.files("app.scenarios").joinpath(_MAPS)
        path = folder.joinpath(f"{self.map}.txt")
        if not path.is_file():
            names = sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".txt"))
            raise ValueError(f"no built-in map {self.map!r}; built-ins: {', '.join(names)}")
        return path.read_text(encoding="utf-8")

    def to_config(self) -> WorldConfig:
        """The simulator's config: map parsed, objects matched to their markers."""
        markers = {o.marker for o in self.objects if o.marker}
        parsed = parse_map(self.map_text(), markers)
        # Markers no object uses are plain floor (a copied map with fewer objects still
        # runs); `dbn validate` warns about them.
        robot: Cell | None = self.robot or parsed.robot
        if robot is None:
            raise ValueError("the map has no robot (9 or R) and the world gives none")
        if parsed.grid.is_wall(robot):
            raise ValueError(f"the robot's start {list(robot)} is a wall")
        objects: list[ObjectSpec] = []
        for o in self.objects:
            marked = parsed.markers.get(o.marker or "", ())
            if len(marked) > 1:
                raise ValueError(f"the map marks object {o.id!r} ({o.marker}) more than once")
            cell = o.cell or (marked[0] if marked else None)
            place = self.placement if o.place == "world" else o.place
            is_random = place == "random" or cell is None
            if cell is not None and parsed.grid.is_wall(cell):
                raise ValueError(f"object {o.id!r} stands on a wall at {list(cell)}")
            objects.append(
                ObjectSpec(
                    id=o.id,
                    name=o.name,
                    kind=o.kind,
                    cell=cell,
                    portable=o.portable,
                    marker=o.marker or "3",
                    random=is_random,
                    region=o.region,
                    tag=o.tag,
                )
            )
        return WorldConfig(
            grid=parsed.grid,
            robot=robot,
            objects=tuple(objects),
            sense_radius=self.sense_radius,
            tag_radius=self.tag_radius,
            near_radius=self.near_radius,
            spacing=self.spacing,
        )
