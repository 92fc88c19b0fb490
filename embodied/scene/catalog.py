"""The object catalog: fixture and prop classes with VirtualHome class names and properties.

Class names, categories and properties follow VirtualHome's environment graphs (the scene
`class_name`s, and `resources/properties_data.json`), restricted to what the physical model really
supports: a class has CAN_OPEN only when it has a door or drawer joint, HAS_SWITCH only when it
has a rocker switch joint, SURFACES only when it exposes a support surface and CONTAINERS only when
it has an interior volume. `aliases` lists VirtualHome / program spellings that map to a class.

Both registries are plain dicts; add an entry and it is built, generated and tested automatically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from embodied.scene.geometry import RGBA, FixtureGeometry, Vec3
from embodied.scene.templates import TEMPLATES, CabinetParams, Closure, ControlStrip

Placement = Literal["wall", "center", "mounted"]


class UnknownClassError(ValueError):
    """An object class that the catalog does not define; the message lists the valid ones."""


@dataclass(frozen=True)
class FixtureClass:
    """Static furniture / appliance class. `size` is (width, depth, height) in metres."""

    name: str
    category: str
    properties: frozenset[str]
    template: str
    size: Vec3
    placement: Placement
    rgba: RGBA
    params: dict[str, Any] | CabinetParams = field(default_factory=dict)  # the template's parameters
    mount_hosts: tuple[str, ...] = ()
    aliases: tuple[str, ...] = ()
    mount_front: bool = False  # mounted at the host's front edge (its switch or interior is used), else at the back
    wall_mounted: bool = False  # its parts hang on the wall at the height its template gives (a light switch), over free floor

    def geometry(self, size: Vec3 | None = None) -> FixtureGeometry:
        return TEMPLATES[self.template](size or self.size, self.params)

    def param(self, key: str, default: Any = None) -> Any:
        """One of the template's parameters by name, in whichever form the class gives them (a dict, or a cabinet's CabinetParams)."""
        return self.params.get(key, default) if isinstance(self.params, dict) else getattr(self.params, key, default)

    @property
    def states(self) -> tuple[str, ...]:
        """State names this class can be in (VirtualHome vocabulary)."""
        out: tuple[str, ...] = ()
        if "CAN_OPEN" in self.properties:
            out += ("OPEN", "CLOSED")
        if "HAS_SWITCH" in self.properties:
            out += ("ON", "OFF")
        if "SURFACES" in self.properties:  # a table top can be wiped (non-physical, kept in attributes)
            out += ("CLEAN", "DIRTY")
        return out


PropShapeKind = Literal["box", "cylinder", "mesh"]


@dataclass(frozen=True)
class PropClass:
    """A graspable free body. The body origin is the centre of its bottom face.

    `size` holds half sizes: box (hx, hy, hz); cylinder (radius, half height); mesh: the half
    extents the unit mesh is scaled to. `hosts` are the fixture classes it is placed on or in.
    """

    name: str
    category: str
    properties: frozenset[str]
    shape: PropShapeKind
    size: Vec3
    mass: float
    rgba: RGBA
    hosts: tuple[str, ...]
    mesh: str | None = None
    aliases: tuple[str, ...] = ()
    dirtiable: bool = False

    @property
    def height(self) -> float:
        return 2.0 * (self.size[1] if self.shape == "cylinder" else self.size[2])

    @property
    def half_xy(self) -> tuple[float, float]:
        """Half extents of the footprint in the prop's own frame (m)."""
        if self.shape == "cylinder":
            return (self.size[0], self.size[0])
        return (self.size[0], self.size[1])

    @property
    def grasp_width(self) -> float:
        """The narrowest horizontal width, across which the gripper closes (m)."""
        return 2.0 * min(self.half_xy)


def _p(*names: str) -> frozenset[str]:
    return frozenset(names)


WOOD = (0.55, 0.38, 0.24, 1.0)
LIGHT_WOOD = (0.72, 0.58, 0.4, 1.0)
WHITE = (0.9, 0.9, 0.92, 1.0)
STEEL = (0.62, 0.64, 0.67, 1.0)
COUNTER_TOP = (0.35, 0.35, 0.38, 1.0)
FABRIC = (0.3, 0.42, 0.6, 1.0)
BLACK = (0.1, 0.1, 0.12, 1.0)

_SOFA = [
    ("base", (0, 0.05, 0.15), (0.5, 0.45, 0.15)),
    ("seat", (0, 0.08, 0.43), (0.45, 0.4, 0.13)),
    ("backrest", (0, -0.38, 0.62), (0.5, 0.12, 0.38)),
    ("arm_left", (-0.47, 0.05, 0.62), (0.03, 0.45, 0.12)),
    ("arm_right", (0.47, 0.05, 0.62), (0.03, 0.45, 0.12)),
]
_BED = [
    ("frame", (0, 0.03, 0.15), (0.5, 0.47, 0.15), WOOD),
    ("mattress", (0, 0.03, 0.42), (0.48, 0.45, 0.12), (0.93, 0.93, 0.95, 1.0)),
    ("headboard", (0, -0.48, 0.6), (0.5, 0.02, 0.4), WOOD),
]
_SOLID = [("body", (0, 0, 0.5), (0.5, 0.5, 0.5))]
_COUNTER = [
    ("base", (0, -0.02, 0.47), (0.49, 0.47, 0.47)),
    ("countertop", (0, 0, 0.97), (0.5, 0.5, 0.03), COUNTER_TOP),
]
_TOILET = [
    ("bowl", (0, 0.12, 0.28), (0.45, 0.3, 0.28)),
    ("seat", (0, 0.12, 0.58), (0.47, 0.32, 0.02), (0.95, 0.95, 0.95, 1.0)),
    ("tank", (0, -0.38, 0.68), (0.48, 0.12, 0.32)),
]
_CHAIR = [
    ("seat", (0, 0, 0.25), (0.5, 0.5, 0.25)),
    ("backrest", (0, -0.45, 0.75), (0.5, 0.05, 0.25)),
]
_TV = [
    ("foot", (0, 0, 0.1), (0.2, 0.5, 0.1), BLACK),
    ("neck", (0, -0.1, 0.25), (0.04, 0.15, 0.05), BLACK),
    ("screen", (0, -0.1, 0.6), (0.5, 0.18, 0.4), BLACK),
]
_LAMP = [
    ("lamp_base", (0, 0, 0.1), (0.35, 0.35, 0.1), (0.75, 0.7, 0.55, 1.0)),
    ("stem", (0, 0, 0.45), (0.05, 0.05, 0.35), STEEL),
    ("shade", (0, 0, 0.85), (0.5, 0.5, 0.15), (0.97, 0.93, 0.8, 1.0)),
]
_COMPUTER = [
    ("foot", (0, -0.1, 0.03), (0.25, 0.4, 0.03), BLACK),
    ("neck", (0, -0.25, 0.15), (0.05, 0.1, 0.12), BLACK),
    ("monitor", (0, -0.1, 0.62), (0.5, 0.12, 0.38), BLACK),
]
_SWITCH_PLATE = [("plate", (0, 0, 0.96), (0.5, 0.5, 0.04))]  # a plate at the top of a floor-to-plate footprint on the wall
_FAUCET = [
    ("base", (0, -0.1, 0.1), (0.4, 0.4, 0.1), STEEL),
    ("column", (0, -0.2, 0.5), (0.15, 0.15, 0.4), STEEL),
    ("spout", (0, 0.1, 0.85), (0.12, 0.4, 0.08), STEEL),
]
_RADIO = [("body", (0, 0, 0.5), (0.5, 0.5, 0.5)), ("speaker", (-0.25, 0.48, 0.5), (0.2, 0.03, 0.3), BLACK)]
_COFFEEMAKER = [
    ("base", (0, 0.1, 0.06), (0.5, 0.4, 0.06)),
    ("tower", (0, -0.25, 0.55), (0.5, 0.25, 0.45)),
    ("head", (0, 0.15, 0.9), (0.5, 0.35, 0.1)),
]
_TOASTER = [("body", (0, 0, 0.5), (0.5, 0.45, 0.5))]


FIXTURE_CLASSES: dict[str, FixtureClass] = {
    f.name: f
    for f in [
        FixtureClass(
            "fridge",
            "Appliances",
            _p("CAN_OPEN", "CONTAINERS", "HAS_PLUG"),
            "cabinet",
            (0.75, 0.7, 1.75),
            "wall",
            WHITE,
            CabinetParams(closure=Closure.DOOR, levels=3, plinth=0.05, top_surface=False, handle_z=1.05),
            aliases=("freezer",),
        ),
        FixtureClass(
            "kitchencabinet",
            "Furniture",
            _p("CAN_OPEN", "CONTAINERS", "SURFACES"),
            "cabinet",
            (0.8, 0.55, 0.86),
            "wall",
            LIGHT_WOOD,
            CabinetParams(closure=Closure.DOOR, levels=1, plinth=0.1, top_rgba=COUNTER_TOP),
            aliases=("kitchencabinets", "kitchen_cabinet", "cupboard"),
        ),
        FixtureClass(
            "kitchencounter",
            "Furniture",
            _p("SURFACES"),
            "block",
            (1.4, 0.6, 0.9),
            "wall",
            LIGHT_WOOD,
            {"boxes": _COUNTER, "surface": ("top", "countertop")},
            aliases=("kitchen_counter",),
        ),
        FixtureClass("sink", "Furniture", _p("CONTAINERS", "RECIPIENT"), "sink", (0.8, 0.6, 0.9), "wall", STEEL, {}),
        FixtureClass(
            "stove",
            "Appliances",
            _p("SURFACES", "CAN_OPEN", "CONTAINERS", "HAS_SWITCH"),
            "cabinet",
            (0.76, 0.65, 0.9),
            "wall",
            STEEL,
            CabinetParams(closure=Closure.DOOR, levels=1, control=ControlStrip.TOP, burners=True, top_rgba=BLACK),
            aliases=("oven",),
        ),
        FixtureClass(
            "dishwasher",
            "Appliances",
            _p("CAN_OPEN", "CONTAINERS", "HAS_SWITCH"),
            "cabinet",
            (0.6, 0.6, 0.86),
            "wall",
            WHITE,
            CabinetParams(closure=Closure.DOOR, levels=1, plinth=0.1, control=ControlStrip.TOP, top_surface=False),
        ),
        FixtureClass(
            "washingmachine",
            "Appliances",
            _p("CAN_OPEN", "CONTAINERS", "HAS_SWITCH", "HAS_PLUG", "RECIPIENT"),
            "cabinet",
            (0.6, 0.6, 0.86),
            "wall",
            WHITE,
            # a front loader's drum sits well above the floor
            CabinetParams(closure=Closure.DOOR, levels=1, plinth=0.22, control=ControlStrip.TOP, top_surface=False),
            aliases=("washing_machine",),
        ),
        FixtureClass(
            "microwave",
            "Appliances",
            _p("CAN_OPEN", "CONTAINERS", "HAS_SWITCH", "HAS_PLUG"),
            "cabinet",
            (0.5, 0.38, 0.3),
            "mounted",
            (0.85, 0.85, 0.87, 1.0),
            CabinetParams(closure=Closure.DOOR, levels=1, plinth=0.0, control=ControlStrip.RIGHT, top_surface=False),
            mount_hosts=("kitchencounter", "kitchencabinet"),
        ),
        FixtureClass(
            "coffeemaker",
            "Appliances",
            _p("HAS_SWITCH", "HAS_PLUG"),
            "block",
            (0.22, 0.25, 0.32),
            "mounted",
            BLACK,
            {"boxes": _COFFEEMAKER, "rocker": (0.0, 0.9)},  # on the head's front, above the cup recess
            mount_front=True,
            mount_hosts=("kitchencounter", "kitchencabinet"),
            aliases=("coffe_maker",),
        ),
        FixtureClass(
            "toaster",
            "Appliances",
            _p("HAS_SWITCH", "HAS_PLUG"),
            "block",
            (0.28, 0.18, 0.2),
            "mounted",
            STEEL,
            {"boxes": _TOASTER, "rocker": (0.25, 0.45)},
            mount_front=True,
            mount_hosts=("kitchencounter", "kitchencabinet"),
        ),
        FixtureClass(
            "kitchentable",
            "Furniture",
            _p("SURFACES"),
            "table",
            (1.2, 0.8, 0.75),
            "center",
            WOOD,
            {},
            aliases=("kitchen_table", "diningtable", "table"),
        ),
        FixtureClass("coffeetable", "Furniture", _p("SURFACES"), "table", (1.0, 0.55, 0.42), "center", WOOD, {}, aliases=("coffee_table",)),
        FixtureClass("desk", "Furniture", _p("SURFACES"), "table", (1.2, 0.6, 0.75), "wall", LIGHT_WOOD, {}),
        FixtureClass(
            "bookshelf",
            "Furniture",
            _p("CONTAINERS"),  # shelves are modelled as interiors: things go INSIDE a bookshelf
            "cabinet",
            (0.9, 0.35, 1.6),
            "wall",
            WOOD,
            CabinetParams(closure=Closure.OPEN, levels=3, plinth=0.05, top_surface=False),
        ),
        FixtureClass(
            "sofa",
            "Furniture",
            _p("SURFACES", "SITTABLE", "LIEABLE"),
            "block",
            (1.9, 0.85, 0.8),
            "wall",
            FABRIC,
            {"boxes": _SOFA, "surface": ("seat", "seat")},
            aliases=("couch", "love_seat"),
        ),
        FixtureClass(
            "tvstand", "Furniture", _p("SURFACES"), "block", (1.2, 0.45, 0.5), "wall", WOOD, {"boxes": _SOLID, "surface": ("top", "body")}
        ),
        FixtureClass(
            "tv",
            "Electronics",
            _p("HAS_SWITCH", "HAS_PLUG", "LOOKABLE"),
            "block",
            (0.9, 0.15, 0.6),
            "mounted",
            BLACK,
            {"boxes": _TV, "rocker": (0.1, 0.1)},
            mount_hosts=("tvstand",),
            aliases=("television",),
        ),
        FixtureClass(
            "bed",
            "Furniture",
            _p("SURFACES", "SITTABLE", "LIEABLE"),
            "block",
            (1.4, 2.0, 0.6),
            "wall",
            (0.8, 0.8, 0.85, 1.0),
            {"boxes": _BED, "surface": ("top", "mattress")},
        ),
        FixtureClass(
            "nightstand",
            "Furniture",
            _p("SURFACES", "CAN_OPEN", "CONTAINERS"),
            "cabinet",
            (0.48, 0.42, 0.56),
            "wall",
            WOOD,
            CabinetParams(closure=Closure.DRAWER, drawer_height=0.13),
        ),
        FixtureClass(
            "tablelamp",
            "Lamps",
            _p("HAS_SWITCH"),
            "block",
            (0.22, 0.22, 0.45),
            "mounted",
            (0.75, 0.7, 0.55, 1.0),
            {"boxes": _LAMP, "rocker": (0.0, 0.12)},
            mount_front=True,
            mount_hosts=("nightstand", "desk"),
            aliases=("lamp", "table_lamp"),
        ),
        FixtureClass(
            "computer",
            "Electronics",
            _p("HAS_SWITCH", "LOOKABLE"),
            "block",
            (0.45, 0.18, 0.38),
            "mounted",
            BLACK,
            {"boxes": _COMPUTER, "rocker": (0.3, 0.3)},
            mount_front=True,
            mount_hosts=("desk",),
        ),
        FixtureClass(
            "bathroomcabinet",
            "Furniture",
            _p("CAN_OPEN", "CONTAINERS", "SURFACES"),
            "cabinet",
            (0.6, 0.4, 0.8),
            "wall",
            WHITE,
            CabinetParams(closure=Closure.DOOR, levels=1, plinth=0.1),
            aliases=("bathroom_cabinet",),
        ),
        FixtureClass(
            "bathroomcounter",
            "Furniture",
            _p("SURFACES"),
            "block",
            (1.0, 0.55, 0.85),
            "wall",
            WHITE,
            {"boxes": _COUNTER, "surface": ("top", "countertop")},
            aliases=("bathroom_counter",),
        ),
        FixtureClass(
            "closet",
            "Furniture",
            _p("CAN_OPEN", "CONTAINERS"),
            "cabinet",
            (1.0, 0.6, 2.0),
            "wall",
            LIGHT_WOOD,
            CabinetParams(closure=Closure.DOOR, levels=3, plinth=0.05, top_surface=False, handle_z=1.05),
            aliases=("wardrobe",),
        ),
        FixtureClass(
            "lightswitch",
            "Electronics",
            _p("HAS_SWITCH"),
            "block",
            (0.1, 0.04, 1.25),
            "wall",
            WHITE,
            {"boxes": _SWITCH_PLATE, "rocker": (0.0, 0.96)},
            wall_mounted=True,
            aliases=("light_switch", "light", "lighting"),
        ),
        FixtureClass(
            "faucet",
            "Furniture",
            _p("HAS_SWITCH"),
            "block",
            (0.12, 0.16, 0.25),
            "mounted",
            STEEL,
            {"boxes": _FAUCET, "rocker": (0.0, 0.1)},
            mount_front=True,
            mount_hosts=("kitchencounter", "bathroomcounter"),
            aliases=("tap",),
        ),
        FixtureClass(
            "radio",
            "Electronics",
            _p("HAS_SWITCH", "HAS_PLUG"),
            "block",
            (0.3, 0.18, 0.2),
            "mounted",
            BLACK,
            {"boxes": _RADIO, "rocker": (0.3, 0.5)},
            mount_front=True,
            mount_hosts=("nightstand", "desk", "coffeetable", "tvstand"),
            aliases=("stereo", "cd_player"),
        ),
        FixtureClass("toilet", "Furniture", _p("SITTABLE"), "block", (0.42, 0.65, 0.75), "wall", WHITE, {"boxes": _TOILET}),
        FixtureClass("chair", "Furniture", _p("SITTABLE"), "block", (0.45, 0.45, 0.9), "wall", LIGHT_WOOD, {"boxes": _CHAIR}),
    ]
}

# The hinged room door that a doorway may carry. It is not placed by the catalog's generator
# rules; the builder creates it from the `DoorwaySpec`.
DOOR_CLASS = FixtureClass("door", "Doors", _p("CAN_OPEN"), "door", (0.9, 0.04, 2.05), "wall", LIGHT_WOOD, {})

KITCHEN_SURFACES = ("kitchentable", "kitchencounter", "kitchencabinet")
DISH_HOSTS = (*KITCHEN_SURFACES, "sink", "dishwasher")  # not the microwave: grasping inside it is unreliable
FOOD_HOSTS = ("kitchentable", "kitchencounter", "fridge", "kitchencabinet")
LIVING_HOSTS = ("coffeetable", "desk", "sofa", "tvstand", "bookshelf", "nightstand", "bed")
BATH_HOSTS = ("bathroomcounter", "bathroomcabinet", "washingmachine")

_G = "GRABBABLE"
PROP_CLASSES: dict[str, PropClass] = {
    p.name: p
    for p in [
        PropClass(
            "cup",
            "Props",
            _p(_G, "RECIPIENT", "POURABLE", "MOVABLE"),
            "cylinder",
            (0.035, 0.05, 0),
            0.15,
            (0.92, 0.92, 0.9, 1.0),
            DISH_HOSTS,
            dirtiable=True,
        ),
        PropClass(
            "mug",
            "Props",
            _p(_G, "RECIPIENT", "POURABLE", "MOVABLE"),
            "cylinder",
            (0.04, 0.05, 0),
            0.25,
            (0.8, 0.25, 0.2, 1.0),
            DISH_HOSTS,
            aliases=("coffee_cup",),
            dirtiable=True,
        ),
        PropClass(
            "waterglass",
            "Props",
            _p(_G, "RECIPIENT", "POURABLE", "MOVABLE"),
            "cylinder",
            (0.032, 0.06, 0),
            0.2,
            (0.6, 0.8, 0.95, 0.6),
            DISH_HOSTS,
            aliases=("drinking_glass", "glass"),
            dirtiable=True,
        ),
        PropClass(
            "wineglass",
            "Props",
            _p(_G, "RECIPIENT", "POURABLE", "MOVABLE"),
            "mesh",
            (0.035, 0.035, 0.09),
            0.18,
            (0.75, 0.85, 0.95, 0.6),
            KITCHEN_SURFACES + ("dishwasher",),
            mesh="wineglass",
            aliases=("wine_glass",),
            dirtiable=True,
        ),
        PropClass(
            "plate",
            "Food",
            _p(_G, "RECIPIENT", "SURFACES", "MOVABLE"),
            "cylinder",
            (0.065, 0.01, 0),
            0.3,
            (0.95, 0.95, 0.97, 1.0),
            (*KITCHEN_SURFACES, "sink", "dishwasher"),  # too flat to grasp from the side in a microwave
            dirtiable=True,
        ),
        PropClass(
            "dishbowl",
            "Food",
            _p(_G, "RECIPIENT", "MOVABLE"),
            "cylinder",
            (0.06, 0.03, 0),
            0.3,
            (0.85, 0.9, 0.95, 1.0),
            DISH_HOSTS,
            aliases=("bowl", "dish_bowl"),
            dirtiable=True,
        ),
        PropClass(
            "cookingpot",
            "Props",
            _p(_G, "RECIPIENT", "MOVABLE"),
            "cylinder",
            (0.065, 0.05, 0),
            0.6,
            (0.3, 0.3, 0.32, 1.0),
            ("stove", "kitchencounter", "kitchencabinet", "sink"),
            aliases=("cooking_pot", "pot"),
            dirtiable=True,
        ),
        PropClass(
            "coffeepot",
            "Appliances",
            _p(_G, "RECIPIENT"),
            "cylinder",
            (0.055, 0.085, 0),
            0.45,
            (0.2, 0.2, 0.22, 1.0),
            KITCHEN_SURFACES,
            aliases=("coffee_pot",),
        ),
        PropClass(
            "apple",
            "Food",
            _p(_G, "EATABLE"),
            "mesh",
            (0.04, 0.04, 0.035),
            0.18,
            (0.8, 0.1, 0.1, 1.0),
            FOOD_HOSTS,
            mesh="fruit",
            aliases=("food_apple",),
        ),
        PropClass(
            "peach", "Food", _p(_G, "EATABLE"), "mesh", (0.037, 0.037, 0.034), 0.15, (0.98, 0.6, 0.35, 1.0), FOOD_HOSTS, mesh="fruit"
        ),
        PropClass("plum", "Food", _p(_G, "EATABLE"), "mesh", (0.03, 0.03, 0.028), 0.08, (0.45, 0.1, 0.4, 1.0), FOOD_HOSTS, mesh="fruit"),
        PropClass(
            "lime",
            "Food",
            _p(_G, "EATABLE"),
            "mesh",
            (0.03, 0.03, 0.028),
            0.08,
            (0.4, 0.75, 0.2, 1.0),
            FOOD_HOSTS,
            mesh="fruit",
            aliases=("food_lime", "food_lemon"),
        ),
        PropClass("pear", "Food", _p(_G, "EATABLE"), "mesh", (0.035, 0.035, 0.05), 0.17, (0.75, 0.8, 0.3, 1.0), FOOD_HOSTS, mesh="pear"),
        PropClass(
            "bellpepper",
            "Food",
            _p(_G, "EATABLE"),
            "mesh",
            (0.04, 0.04, 0.045),
            0.16,
            (0.9, 0.15, 0.1, 1.0),
            FOOD_HOSTS,
            mesh="fruit",
            aliases=("bell_pepper",),
        ),
        PropClass(
            "bananas",
            "Food",
            _p(_G, "EATABLE"),
            "mesh",
            (0.04, 0.09, 0.025),
            0.3,
            (0.95, 0.85, 0.2, 1.0),
            FOOD_HOSTS,
            mesh="banana",
            aliases=("banana", "food_banana"),
        ),
        PropClass("cupcake", "Food", _p(_G, "EATABLE"), "cylinder", (0.035, 0.03, 0), 0.08, (0.85, 0.55, 0.6, 1.0), FOOD_HOSTS),
        PropClass(
            "cereal",
            "Food",
            _p(_G, "EATABLE", "POURABLE"),
            "box",
            (0.03, 0.08, 0.12),
            0.4,
            (0.9, 0.7, 0.2, 1.0),
            ("kitchencabinet", "kitchencounter", "kitchentable"),
            aliases=("food_cereal", "food_oatmeal"),
        ),
        PropClass(
            "milk", "Food", _p(_G, "DRINKABLE", "POURABLE", "CAN_OPEN"), "box", (0.035, 0.035, 0.1), 0.5, (0.95, 0.95, 1.0, 1.0), FOOD_HOSTS
        ),
        PropClass("juice", "Food", _p(_G, "DRINKABLE", "POURABLE"), "cylinder", (0.033, 0.1, 0), 0.45, (1.0, 0.6, 0.1, 1.0), FOOD_HOSTS),
        PropClass(
            "chips",
            "Food",
            _p(_G, "EATABLE"),
            "box",
            (0.045, 0.025, 0.09),
            0.12,
            (0.2, 0.5, 0.9, 1.0),
            ("kitchencabinet", "kitchencounter", "coffeetable", "kitchentable"),
        ),
        PropClass(
            "candybar",
            "Food",
            _p(_G, "EATABLE"),
            "box",
            (0.018, 0.06, 0.01),
            0.05,
            (0.45, 0.25, 0.1, 1.0),
            ("kitchencabinet", "coffeetable", "desk", "nightstand"),
        ),
        PropClass(
            "crackers",
            "Props",
            _p(_G, "EATABLE"),
            "box",
            (0.045, 0.03, 0.07),
            0.2,
            (0.85, 0.75, 0.45, 1.0),
            ("kitchencabinet", "kitchencounter", "kitchentable"),
        ),
        PropClass(
            "salmon",
            "Food",
            _p(_G, "EATABLE"),
            "box",
            (0.045, 0.07, 0.018),
            0.3,
            (0.98, 0.55, 0.45, 1.0),
            ("fridge", "kitchencounter"),
            aliases=("food_fish",),
        ),
        PropClass(
            "chicken",
            "Food",
            _p(_G, "EATABLE"),
            "box",
            (0.05, 0.07, 0.03),
            0.5,
            (0.95, 0.8, 0.65, 1.0),
            ("fridge", "kitchencounter"),
            aliases=("food_chicken", "food_turkey"),
        ),
        PropClass(
            "condimentbottle",
            "Props",
            _p(_G, "POURABLE"),
            "cylinder",
            (0.025, 0.08, 0),
            0.3,
            (0.7, 0.15, 0.1, 1.0),
            ("kitchencounter", "kitchencabinet", "fridge", "kitchentable"),
            aliases=("condiment_bottle", "sauce", "oil"),
        ),
        PropClass(
            "dishwashingliquid",
            "Props",
            _p(_G, "POURABLE"),
            "box",
            (0.03, 0.02, 0.1),
            0.4,
            (0.3, 0.8, 0.4, 1.0),
            ("sink", "kitchencounter", "kitchencabinet"),
            aliases=("dish_soap", "detergent", "cleaning_bottle"),
        ),
        PropClass(
            "washingsponge",
            "Props",
            _p(_G),
            "box",
            (0.035, 0.05, 0.02),
            0.03,
            (0.95, 0.85, 0.1, 1.0),
            ("sink", "kitchencounter", "bathroomcounter"),
            aliases=("sponge", "washing_sponge"),
        ),
        PropClass(
            "book",
            "Props",
            _p(_G, "CAN_OPEN", "READABLE", "HAS_PAPER", "MOVABLE"),
            "box",
            (0.06, 0.09, 0.015),
            0.35,
            (0.2, 0.35, 0.6, 1.0),
            LIVING_HOSTS,
            aliases=("novel", "textbook"),
        ),
        PropClass(
            "remotecontrol",
            "Props",
            _p(_G, "HAS_PLUG"),
            "box",
            (0.025, 0.08, 0.012),
            0.15,
            (0.15, 0.15, 0.15, 1.0),
            ("coffeetable", "sofa", "tvstand", "nightstand", "desk"),
            aliases=("remote_control", "controller"),
        ),
        PropClass(
            "cellphone",
            "Props",
            _p(_G, "HAS_PLUG"),
            "box",
            (0.036, 0.072, 0.006),
            0.18,
            (0.05, 0.05, 0.08, 1.0),
            ("coffeetable", "desk", "nightstand", "bed", "sofa"),
            aliases=("phone",),
        ),
        PropClass("mouse", "Electronics", _p(_G, "HAS_PLUG"), "box", (0.03, 0.05, 0.018), 0.1, (0.8, 0.8, 0.82, 1.0), ("desk",)),
        PropClass(
            "towel",
            "Props",
            _p(_G, "COVER_OBJECT"),
            "box",
            (0.055, 0.1, 0.02),
            0.25,
            (0.55, 0.75, 0.85, 1.0),
            ("bathroomcounter", "bathroomcabinet", "washingmachine", "bed"),
            dirtiable=True,
        ),
        PropClass(
            "toothbrush",
            "Props",
            _p(_G, "RECIPIENT"),
            "box",
            (0.01, 0.09, 0.01),
            0.03,
            (0.2, 0.7, 0.9, 1.0),
            ("bathroomcounter", "bathroomcabinet"),
        ),
        PropClass(
            "toothpaste",
            "Props",
            _p(_G, "CREAM", "POURABLE"),
            "box",
            (0.022, 0.08, 0.018),
            0.12,
            (0.95, 0.95, 0.95, 1.0),
            ("bathroomcounter", "bathroomcabinet"),
            aliases=("tooth_paste",),
        ),
        PropClass(
            "barsoap",
            "Props",
            _p(_G, "CREAM"),
            "box",
            (0.035, 0.05, 0.016),
            0.12,
            (0.95, 0.85, 0.9, 1.0),
            ("bathroomcounter", "bathroomcabinet", "sink"),
            aliases=("soap", "face_soap"),
        ),
        PropClass(
            "hairproduct",
            "Props",
            _p(_G, "POURABLE"),
            "cylinder",
            (0.025, 0.08, 0),
            0.3,
            (0.5, 0.2, 0.6, 1.0),
            ("bathroomcounter", "bathroomcabinet"),
            aliases=("shampoo",),
        ),
        PropClass(
            "facecream",
            "Props",
            _p(_G, "CAN_OPEN", "CREAM"),
            "cylinder",
            (0.03, 0.022, 0),
            0.1,
            (0.95, 0.9, 0.8, 1.0),
            ("bathroomcounter", "bathroomcabinet", "nightstand"),
            aliases=("after_shave", "facial_cleanser"),
        ),
    ]
}


def _unknown(kind: str, name: str, valid: dict[str, Any]) -> UnknownClassError:
    return UnknownClassError(f"unknown {kind} class '{name}'; valid {kind} classes: {', '.join(sorted(valid))}")


def fixture_class(name: str) -> FixtureClass:
    """Look up a fixture class (or the room 'door'); the error lists the valid names."""
    if name == DOOR_CLASS.name:
        return DOOR_CLASS
    if name not in FIXTURE_CLASSES:
        raise _unknown("fixture", name, FIXTURE_CLASSES)
    return FIXTURE_CLASSES[name]


def prop_class(name: str) -> PropClass:
    """Look up a prop class; the error lists the valid names."""
    if name not in PROP_CLASSES:
        raise _unknown("prop", name, PROP_CLASSES)
    return PROP_CLASSES[name]


def canonical_class(name: str) -> str | None:
    """Map a VirtualHome or program spelling to a catalog class name (None when unknown)."""
    key = name.lower().replace(" ", "")
    for registry in (FIXTURE_CLASSES, PROP_CLASSES):
        for cls in registry.values():
            if key == cls.name or key in cls.aliases or key.replace("_", "") == cls.name:
                return cls.name
    return None
