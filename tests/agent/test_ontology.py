"""The ontology (`app.agent.ontology`, thesis §6.5.1 / §7.3 item 1): matching, merging, policy."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import ValidationError

from app.agent.ontology import (
    MAX_GROUPS,
    MAX_TERMS,
    Ontology,
    OntologySpec,
    known_terms,
)
from app.agent.tags import WirelessTagManager
from app.engine.links import build_links
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.vocabulary import GoalStatus, LinkType


def onto(synonyms: list[list[str]] | None = None, is_a: dict[str, str] | None = None) -> Ontology:
    result = Ontology()
    assert result.merge(OntologySpec(synonyms=synonyms or [], is_a=is_a or {}), source=None) == []
    return result


# --- matching --------------------------------------------------------------------------


def test_canonicalise_when_synonyms_then_every_term_becomes_the_groups_first() -> None:
    o = onto([["Mug", "Cup"]])
    assert o.canonicalise("Have Cup") == "Have Mug"
    assert o.canonicalise("have  CUP") == "have Mug"
    assert o.canonicalise("Cup Full") == "Mug Full"
    assert o.canonicalise("Have Mug") == "Have Mug"


def test_canonicalise_when_term_is_part_of_a_word_then_no_match() -> None:
    o = onto([["Mug", "Cup"]])
    assert o.canonicalise("Cupboard Open") == "Cupboard Open"
    assert o.canonicalise("Teacup Found") == "Teacup Found"


def test_canonicalise_when_terms_overlap_then_longest_from_the_left_wins() -> None:
    o = onto([["Coffee Cup", "Beaker"], ["Cup", "Mug"]])
    assert o.canonicalise("Have Coffee Cup") == "Have Coffee Cup"
    assert o.canonicalise("Have Beaker") == "Have Coffee Cup"
    assert o.canonicalise("Have Cup") == "Have Cup"
    assert o.canonicalise("Have Mug") == "Have Cup"
    assert o.canonicalise("Mug Beaker") == "Cup Coffee Cup"


def test_is_a_when_narrower_held_then_broader_holds_not_the_reverse() -> None:
    o = onto(is_a={"Mug": "Container", "Container": "Thing"})
    assert o.broader("Have Mug") == ("Have Container", "Have Thing")
    assert o.broader("Have Container") == ("Have Thing",)
    assert o.broader("Have Thing") == ()
    state = WorldState(o.expand(["Have Mug"]))
    assert {"have container", "have thing"} <= state.keys
    assert "have mug" not in WorldState(o.expand(["Have Container"])).keys


def test_is_a_through_synonyms_then_both_spellings_expand() -> None:
    o = onto([["Mug", "Cup"]], {"Cup": "Container"})
    assert o.broader("Have Mug") == ("Have Container",)
    assert o.broader("Have Cup") == ("Have Container",)


def test_is_a_when_two_terms_in_a_proposition_then_each_replaced_independently() -> None:
    o = onto(is_a={"Mug": "Container", "Tea": "Drink"})
    assert set(o.broader("Mug Of Tea")) == {
        "Container Of Tea",
        "Mug Of Drink",
        "Container Of Drink",
    }


def test_behaviour_when_ontology_then_lists_canonical_and_adds_expanded_and_target_resolved() -> (
    None
):
    o = onto([["Mug", "Cup"]], {"Mug": "Container"})
    taught = Behaviour(
        "Brew",
        ("Have Cup", "Near Machine"),
        ("Cup Used",),
        ("Have Cup",),
        {"type": "use", "target": "Cup"},
    )
    b = o.behaviour(taught, ["Mug", "Machine"])
    assert b.preconditions == ("Have Mug", "Near Machine")
    assert b.add == ("Mug Used", "Container Used")
    assert b.delete == ("Have Mug", "Have Container")
    assert b.action == {"type": "use", "target": "Mug"}


def test_resolve_target_when_class_holds_two_objects_then_unchanged() -> None:
    o = onto([["Mug", "Cup", "Beaker"]])
    assert o.resolve_target("Beaker", ["Mug", "Cup"]) == "Beaker"
    assert o.resolve_target("Beaker", ["Mug"]) == "Mug"
    assert o.resolve_target("Cup", ["Cup", "Mug"]) == "Cup"


def test_links_when_makers_spell_differently_then_only_the_ontology_joins_them() -> None:
    pick = Behaviour("Pick up Mug", ("Near Mug",), ("Have Mug",), ())
    fill = Behaviour("Fill Container", ("Have Container", "Near Tap"), ("Water Drawn",), ())
    brew = Behaviour("Brew", ("Have Cup", "Water Drawn"), ("Coffee Made",), ())
    goal = Goal("Make Coffee", "Coffee Made", 1.0, GoalStatus.ACTIVE)
    state = WorldState(["Near Mug", "Near Tap"])

    def predecessors(bs: list[Behaviour]) -> set[tuple[str, str]]:
        links = build_links(bs, [goal], state)
        return {(x.source, x.target) for x in links if x.type is LinkType.PREDECESSOR}

    # a predecessor link runs from the behaviour that needs p to the one that adds p
    assert ("Fill Container", "Pick up Mug") not in predecessors([pick, fill, brew])
    o = onto([["Mug", "Cup"]], {"Mug": "Container"})
    mapped = [o.behaviour(b) for b in (pick, fill, brew)]
    assert {("Fill Container", "Pick up Mug"), ("Brew", "Pick up Mug")} <= predecessors(mapped)


def test_matches_when_mapped_then_listed_for_the_network_view() -> None:
    o = onto([["Mug", "Cup"]], {"Mug": "Container"})
    texts = [m.text() for m in o.matches(["Have Cup", "Near Tap"])]
    assert texts == ["Have Cup ≡ Have Mug", "Have Cup ⊑ Have Container"]


# --- validation and merging -------------------------------------------------------------


@pytest.mark.parametrize(
    ("document", "message"),
    [
        ({"is_a": {"A": "B", "B": "A"}}, "cycle"),
        ({"synonyms": [["A", "B"]], "is_a": {"A": "C", "C": "B"}}, "cycle"),
        ({"synonyms": [["A", "B"]], "is_a": {"A": "B"}}, "broader than itself"),
        ({"synonyms": [["A"]]}, "at least 2"),
        ({"synonyms": [["A", "a"]]}, "twice"),
        ({"synonyms": [["one two three four five", "x"]]}, "more than 4 words"),
        ({"synonyms": [["A\u202e", "B"]]}, r"U\+202E"),
        ({"synonyms": [[f"t{i}", f"u{i}"] for i in range(MAX_GROUPS + 1)]}, "at most 16"),
        ({"equivalent": []}, "Extra inputs"),
    ],
)
def test_spec_when_incoherent_or_unbounded_then_error_names_it(
    document: dict[str, object], message: str
) -> None:
    with pytest.raises(ValidationError, match=message):
        OntologySpec.model_validate(document)


def test_merge_when_groups_share_a_term_then_one_class_keeps_the_first_canonical() -> None:
    o = onto([["Mug", "Cup"]])
    assert o.merge(OntologySpec(synonyms=[["Beaker", "Cup"]]), source="lab") == []
    assert o.canonicalise("Have Beaker") == "Have Mug"
    assert sorted(o.synonyms_of("cup")) == ["Beaker", "Cup", "Mug"]


def test_merge_when_full_then_further_entries_refused() -> None:
    o = Ontology()
    groups = [[f"a{i}", f"b{i}"] for i in range(MAX_TERMS // 2)]
    for start in range(0, len(groups), 16):
        assert o.merge(OntologySpec(synonyms=groups[start : start + 16]), source=None) == []
    [why] = o.merge(OntologySpec(synonyms=[["x", "y"]]), source=None)
    assert "256 terms" in why


SENSED = ["Have Mug", "Near Mug", "Mug Found", "Have Cup", "Near Cup", "Cup Found", "Hand Empty"]


def tag_merge(
    o: Ontology, spec: OntologySpec, props: list[str], goals: list[str] = ()
) -> list[str]:  # type: ignore[assignment]
    known = known_terms([*SENSED, *props, *goals])
    protected = known_terms([*SENSED, *goals])
    return o.merge(spec, source="tag", known=known.__contains__, protected=protected.__contains__)


def test_tag_policy_when_group_joins_own_term_to_a_known_one_then_known_spelling_is_canonical() -> (
    None
):
    o = Ontology()
    assert tag_merge(o, OntologySpec(synonyms=[["Tasse", "Mug"]]), []) == []
    assert o.canonicalise("Have Tasse") == "Have Mug"
    assert o.canonicalise("Have Mug") == "Have Mug"


def test_tag_policy_when_group_makes_two_known_things_one_then_refused_with_reason() -> None:
    o = Ontology()
    [why] = tag_merge(o, OntologySpec(synonyms=[["Mug", "Cup"]]), [])
    assert "'Mug' and 'Cup'" in why and "already tells apart" in why
    assert o.canonicalise("Have Cup") == "Have Cup"
    [why] = tag_merge(o, OntologySpec(synonyms=[["Near", "Have"]]), [])
    assert "already tells apart" in why
    [why] = tag_merge(o, OntologySpec(synonyms=[["Sugar", "Salt"]]), ["Need Sugar", "Salt Added"])
    assert "already tells apart" in why


def test_tag_policy_when_is_a_broader_term_sensed_or_anothers_goal_then_refused() -> None:
    o = Ontology()
    [why] = tag_merge(o, OntologySpec(is_a={"Mug": "Cup"}), [])
    assert "is sensed or names another source's goal" in why
    [why] = tag_merge(o, OntologySpec(is_a={"Dirt": "Cake"}), [], goals=("Cake Baked",))
    assert "'Cake'" in why
    assert o.broader("Have Mug") == ()
    assert tag_merge(o, OntologySpec(is_a={"Mug": "Container"}), ["Have Container"]) == []
    assert o.broader("Have Mug") == ("Have Container",)


def test_tag_policy_when_synonym_would_smuggle_a_sensed_term_under_is_a_then_refused() -> None:
    o = Ontology()
    assert tag_merge(o, OntologySpec(synonyms=[["Blob", "Cup"]]), []) == []
    [why] = tag_merge(o, OntologySpec(is_a={"Mug": "Blob"}), [])
    assert "'Blob' is sensed" in why


def test_tag_policy_when_one_entry_refused_then_the_others_still_merged() -> None:
    o = Ontology()
    refused = tag_merge(o, OntologySpec(synonyms=[["Mug", "Cup"], ["Tasse", "Mug"]]), [])
    assert len(refused) == 1
    assert o.canonicalise("Have Tasse") == "Have Mug"


def test_snapshot_when_rebuilt_then_same_canonical_forms_and_expansions() -> None:
    o = Ontology()
    tag_merge(o, OntologySpec(synonyms=[["Tasse", "Mug"]], is_a={"Tasse": "Gefäß"}), [])
    again = Ontology.from_data(o.to_data())
    for p in ("Have Tasse", "Have Mug", "Gefäß Full"):
        assert again.canonicalise(p) == o.canonicalise(p)
        assert again.broader(p) == o.broader(p)


def test_tag_with_ontology_when_read_then_validated_with_the_tag() -> None:
    manager = WirelessTagManager()
    tag, reason = manager.parse("a", {"id": "a", "ontology": {"synonyms": [["Mug", "Cup"]]}})
    assert tag is not None and tag.ontology is not None and reason == ""
    tag, reason = manager.parse("a", {"id": "a", "ontology": {"is_a": {"A": "B", "B": "A"}}})
    assert tag is None and reason.startswith("tag does not fit the tag format: ontology")


WORDS = st.sampled_from(["Have", "Near", "Mug", "Cup", "Coffee", "Beaker", "Tea", "Found"])


@given(st.lists(WORDS, min_size=1, max_size=6))
def test_canonicalise_property_idempotent_and_synonyms_agree(words: list[str]) -> None:
    o = onto([["Mug", "Cup"], ["Coffee Cup", "Beaker"]], {"Mug": "Container"})
    p = " ".join(words)
    once = o.canonicalise(p)
    assert o.canonicalise(once) == once
    swapped = " ".join({"Cup": "Mug", "Mug": "Cup"}.get(w, w) for w in words)
    if "Coffee" not in words:
        assert o.canonicalise(swapped).casefold() == once.casefold()
    assert all(o.canonicalise(b) == b for b in o.broader(p))
