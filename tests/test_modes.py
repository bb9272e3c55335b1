import pytest

from wag_gym.modes import ContactMode, mode_types, modes_for_contacts, type_label


def test_canonical_round_trip_and_paper_alias():
    assert str(ContactMode.parse("-R-R")) == "-R-R"
    assert str(ContactMode.parse("R1R2")) == "-R-R"
    assert str(ContactMode.parse("S1R2")) == "-S-R"
    assert str(ContactMode.parse("R2S1")) == "-S-R"
    assert str(ContactMode.parse("R2")) == "---R"
    assert ContactMode.parse("-S-R").paper_name == "S1R2"
    assert ContactMode.parse("SS-R").paper_name is None


@pytest.mark.parametrize("bad", ["", "-R-", "-R-RR", "XR-R", "r1r2", "R1R1", "R3", 3, None])
def test_malformed_mode_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="contact mode"):
        ContactMode.parse(bad)


def test_type_labels_and_counts():
    m = ContactMode.parse("SS-R")
    assert (m.n_rolling, m.n_sliding, m.contacts) == (1, 2, (0, 1, 3))
    assert m.type_label == "2SR"
    assert [type_label(*t) for t in [(2, 0), (1, 1), (1, 2), (0, 3), (0, 4)]] == [
        "RR",
        "RS",
        "2SR",
        "3S",
        "4S",
    ]


def test_mode_types_reproduce_eq_35():
    # planar hand with 4 joints: n_R + n_S <= 4, 3 <= 2 n_R + n_S <= 4 (eq. 34)
    labels = {type_label(*t) for t in mode_types(n_theta=4, object_dof=3, rolling_rows=2)}
    assert labels == {"RR", "RS", "2SR", "3S", "4S"}


def test_mode_types_spatial_counting_eq_22_23():
    # spatial object (6 DOF), rolling contacts constrain 3 velocities: 6 <= 3 n_R + n_S <= n_theta
    types = mode_types(n_theta=9, object_dof=6, rolling_rows=3)
    assert (2, 0) in types and (3, 0) in types and (0, 6) in types and (1, 3) in types
    assert all(r + s <= 9 and 6 <= 3 * r + s <= 9 for r, s in types)
    assert (1, 2) not in types  # 5 rows < 6
    assert mode_types(n_theta=5, object_dof=6, rolling_rows=3) == []
    with pytest.raises(ValueError, match="n_theta"):
        mode_types(n_theta=0)


def test_modes_for_contacts_enumerates_all_assignments():
    modes = [str(m) for m in modes_for_contacts((1, 3))]
    assert modes == ["-R-R", "-R-S", "-S-R", "-S-S"]
    assert len(modes_for_contacts((0, 1, 3))) == 8
