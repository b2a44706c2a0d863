import pytest

from sp_drake.errors import CategoryError, SPError
from sp_drake.sim.scene.placement_rules import RULES
from sp_drake.vocabulary import (EVALUATION_RECEPTACLES, FLOOR_OBJECTS, LLM_PRIOR_RECEPTACLES,
                                 OBJECT_CATEGORIES, canonical_receptacle,
                                 check_object_category, valid_receptacles)


def test_tables_cover_every_object():
    assert len(OBJECT_CATEGORIES) == 9
    assert set(EVALUATION_RECEPTACLES) == set(OBJECT_CATEGORIES)
    assert set(LLM_PRIOR_RECEPTACLES) == set(OBJECT_CATEGORIES)
    assert EVALUATION_RECEPTACLES["trash can"] == ()


def test_synonyms_map_to_built_kinds():
    assert canonical_receptacle("Sofa") == "couch"
    assert canonical_receptacle("shelf") == "shelves"
    assert valid_receptacles("cushion") == ("couch", "bed", "armchair")
    assert valid_receptacles("toaster") == ("kitchen counter",)


def test_unknown_names_raise_clear_errors():
    with pytest.raises(CategoryError, match="unknown object category 'sofa throne'"):
        check_object_category("sofa throne")
    with pytest.raises(SPError, match="unknown receptacle"):
        canonical_receptacle("window sill")
    assert check_object_category("  Table   Lamp ") == "table lamp"


def test_placement_table_covers_exactly_the_evaluation_pairs():
    expected = {(c, r) for c in OBJECT_CATEGORIES if c not in FLOOR_OBJECTS
                for r in valid_receptacles(c)}
    assert set(RULES) == expected


@pytest.mark.parametrize("name, category", [
    ("pillow", "cushion"), ("Sofa Cushion", "cushion"), ("houseplant", "potted plant"),
    ("plant", "potted plant"), ("clock", "alarm clock"), ("notebook computer", "laptop"),
    ("lamp", "table lamp"), ("bin", "trash can"), ("garbage can", "trash can"),
    ("books", "book"), ("vases", "vase"), ("cushions", "cushion"), ("pillows", "cushion"),
    ("table lamps", "table lamp"),
])
def test_synonyms_and_plurals(name, category):
    assert check_object_category(name) == category


def test_unknown_name_lists_what_is_accepted():
    with pytest.raises(CategoryError) as e:
        check_object_category("spaceship")
    assert "cushion" in str(e.value) and "pillow" in str(e.value)
