"""Missions as percept attributes: MiniGrid's and BabyAI's mission strings read into the
slots of their grammar (``docs/minigrid.md#missions``).

Both families word a mission in one small grammar (MiniGrid's ``_gen_mission`` functions;
BabyAI's ``verifier.py``: ``ObjDesc.surface`` and the ``*Instr.surface`` methods)::

    mission  := verb object [relation object] [", then" | "and" | "after you" ...]
    verb     := "go to" | "pick up" | "open" | "put"
              | "get" | "go get" | "fetch" | "go fetch" | "you must fetch"   (= pick up)
    object   := ("the" | "a") [colour] (type | "object") [location]
    location := "in front of you" | "behind you" | "on your left" | "on your right"
    relation := "near" | "next to"

:func:`mission_slots` reads the first clause into six slots, each one attribute of the
percept (:data:`MISSION_ATTRIBUTES`), ``none`` where the mission leaves it empty:

    ``mission_verb``     go_to, pick_up, open, put
    ``mission_colour``   the first object's colour (red, green, blue, purple, yellow, grey)
    ``mission_type``     its type (door, key, ball, box; ``object`` reads as none: any type)
    ``mission_loc``      its location (front, behind, left, right)
    ``mission_colour2``  the second object's colour (put ... near / next to ...)
    ``mission_type2``    its type

"go to the red door" is ``(go_to, red, door, none, none, none)``; "put the blue key near
the grey ball" is ``(put, blue, key, none, grey, ball)``. The slot names follow the
labels' features (a label is ``type[_colour[_state]]``, ``door_red_closed``): the goal
test (``prolog/goal.pl``, its mission features) relates ``mission_colour`` and
``mission_type`` to a cell's or an attribute's colour and type, the ``2`` slots to the
second object. Later clauses of a BabyAI sequence ("..., then ...") are not read.

:func:`has_mission` says whether an env's mission varies between episodes: a MiniGrid
env whose mission space has placeholders, or any BabyAI level. Envs with one fixed
mission (Empty, DoorKey, ...) get no mission attributes: their percepts are unchanged.
"""
from __future__ import annotations

import re

#: MiniGrid's colours (its constants, copied so that nothing here imports MiniGrid): the
#: words a colour slot can hold.
COLOURS: tuple[str, ...] = ("red", "green", "blue", "purple", "yellow", "grey")
#: The six slots, as the percept's attribute names, in this order.
MISSION_ATTRIBUTES: tuple[str, ...] = ("mission_verb", "mission_colour", "mission_type",
                                       "mission_loc", "mission_colour2", "mission_type2")
#: An empty slot.
NONE = "none"
#: The slots' values besides colours (the vocabulary's labels for them).
VERBS: tuple[str, ...] = ("go_to", "pick_up", "open", "put")
TYPES: tuple[str, ...] = ("door", "key", "ball", "box", "goal")
LOCATIONS: tuple[str, ...] = ("front", "behind", "left", "right")

# the verb phrases, longest first at each position; the value is the canonical verb
_VERB_PHRASES: tuple[tuple[tuple[str, ...], str], ...] = (
    (("you", "must", "fetch"), "pick_up"), (("go", "fetch"), "pick_up"),
    (("go", "get"), "pick_up"), (("go", "to"), "go_to"), (("get", "to"), "go_to"),
    (("pick", "up"), "pick_up"), (("fetch",), "pick_up"), (("get",), "pick_up"),
    (("open",), "open"), (("put",), "put"))
_DETERMINERS = ("the", "a", "an")
_CLAUSE_ENDS = ("then", "and", "after")
_LOCATION_PHRASES: tuple[tuple[tuple[str, ...], str], ...] = (
    (("in", "front", "of", "you"), "front"), (("behind", "you"), "behind"),
    (("on", "your", "left"), "left"), (("on", "your", "right"), "right"))


def mission_slots(mission: str, colours: tuple[str, ...]) -> tuple[str, ...]:
    """The six slots of ``mission`` (:data:`MISSION_ATTRIBUTES`' order), ``none`` where
    the mission says nothing; ``colours`` are the colour words. A mission outside the
    grammar reads as whatever of it the grammar recognises (all ``none`` at worst)."""
    words = re.findall(r"[a-z]+", mission.lower())
    verb, i = NONE, 0
    for start in range(len(words)):
        hit = next(((v, len(p)) for p, v in _VERB_PHRASES
                    if tuple(words[start:start + len(p)]) == p), None)
        if hit is not None:
            verb, i = hit[0], start + hit[1]
            break
    objects: list[tuple[str, str, str]] = []
    while i < len(words) and len(objects) < 2 and words[i] not in _CLAUSE_ENDS:
        if words[i] not in _DETERMINERS:
            i += 1
            continue
        i += 1
        colour = typ = loc = NONE
        if i < len(words) and words[i] in colours:
            colour, i = words[i], i + 1
        if i < len(words) and (words[i] in TYPES or words[i] == "object"):
            typ = NONE if words[i] == "object" else words[i]
            i += 1
        for phrase, name in _LOCATION_PHRASES:
            if tuple(words[i:i + len(phrase)]) == phrase:
                loc, i = name, i + len(phrase)
                break
        if colour != NONE or typ != NONE:
            objects.append((colour, typ, loc))
    first = objects[0] if objects else (NONE, NONE, NONE)
    second = objects[1] if len(objects) > 1 else (NONE, NONE, NONE)
    return (verb, first[0], first[1], first[2], second[0], second[1])


def has_mission(env) -> bool:
    """Whether ``env``'s mission varies between episodes: a MiniGrid mission space with
    placeholders, or a BabyAI level (its instructions are drawn at every reset)."""
    u = getattr(env, "unwrapped", env)
    if hasattr(u, "instrs") or type(u).__module__.startswith("minigrid.envs.babyai"):
        return True
    space = getattr(getattr(u, "observation_space", None), "spaces", {}).get("mission")
    return getattr(space, "ordered_placeholders", None) is not None


def mission_labels(colours: tuple[str, ...]) -> tuple[str, ...]:
    """Every value a mission slot can take."""
    return (NONE,) + VERBS + tuple(colours) + TYPES + LOCATIONS


def mission_of(env, colours: tuple[str, ...]) -> dict[str, str]:
    """The slots of ``env``'s current mission by attribute name."""
    u = getattr(env, "unwrapped", env)
    return dict(zip(MISSION_ATTRIBUTES, mission_slots(u.mission, colours)))


class MissionFilter:
    """A Gymnasium wrapper (made on first use, so importing this module imports no
    Gymnasium) whose episodes are those of ``env`` whose mission passes ``keep``, a
    predicate on :func:`mission_of`'s dict: ``reset`` draws episodes until one does
    (the seed, if given, seeds the first draw only). How a colour is held out:

        MissionFilter.wrap(gym.make(ID), lambda m: m["mission_colour"] != "blue")
    """

    @staticmethod
    def wrap(env, keep, colours: tuple[str, ...] | None = None, tries: int = 10_000):
        import gymnasium as gym

        cols = COLOURS if colours is None else colours

        class _Filter(gym.Wrapper):
            def reset(self, *, seed=None, options=None):
                for _ in range(tries):
                    obs, info = self.env.reset(seed=seed, options=options)
                    seed = None
                    if keep(mission_of(self.env, cols)):
                        return obs, info
                raise ValueError(f"no mission passing the filter in {tries} episodes")

        return _Filter(env)
