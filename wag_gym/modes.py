"""Contact modes: which links touch the object and whether each contact rolls or slides.

Canonical text form: four characters for (finger 1 link 1, finger 1 link 2, finger 2 link 1,
finger 2 link 2), each ``-`` (no contact), ``R`` (rolling) or ``S`` (sliding). The paper's
``R1R2`` (subscript = finger number, second links only) is accepted as an alias: ``R1R2`` is
``-R-R``, ``S1R2`` is ``-S-R``.

>>> str(ContactMode.parse("S1R2"))
'-S-R'
>>> ContactMode.parse("SS-R").type_label
'2SR'
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ContactMode",
    "NONE",
    "ROLL",
    "SLIDE",
    "mode_types",
    "type_label",
    "modes_for_contacts",
    "N_MODES",
    "N_RELEASE_MODES",
    "released_link",
    "action_index",
    "decode_mode",
    "mode_index",
    "is_canonical",
]

NONE, ROLL, SLIDE = 0, 1, 2
_CHARS = {"-": NONE, "R": ROLL, "S": SLIDE}
_PAPER_ALIAS = re.compile(r"^(?:([RS])([12]))(?:([RS])([12]))?$")


@dataclass(frozen=True)
class ContactMode:
    """A contact mode: one of ``-``, ``R``, ``S`` for each of the four links.

    Attributes:
        text: The canonical four-character form, e.g. ``"-R-R"``.
    """

    text: str

    def __post_init__(self) -> None:
        if not isinstance(self.text, str) or len(self.text) != 4 or set(self.text) - set(_CHARS):
            raise ValueError(
                f"malformed contact mode {self.text!r}: expected four characters from '-', 'R', "
                f"'S' (finger 1 link 1, finger 1 link 2, finger 2 link 1, finger 2 link 2), "
                f"e.g. '-R-R', or the paper's form such as 'R1R2'"
            )

    @classmethod
    def parse(cls, text: str | ContactMode) -> ContactMode:
        """Parse the canonical form or the paper's second-link alias (``R1R2``, ``S1R2``, ``R2``).

        Raises:
            ValueError: naming the malformed string and the accepted forms.
        """
        if isinstance(text, ContactMode):
            return text
        if not isinstance(text, str):
            raise ValueError(f"a contact mode must be a string, got {text!r}")
        s = text.strip()
        m = _PAPER_ALIAS.match(s)
        if m:
            chars = ["-"] * 4
            pairs = [(m.group(1), m.group(2)), (m.group(3), m.group(4))]
            seen = set()
            for letter, finger in pairs:
                if letter is None:
                    continue
                if finger in seen:
                    raise ValueError(
                        f"malformed contact mode {text!r}: finger {finger} given twice"
                    )
                seen.add(finger)
                chars[2 * (int(finger) - 1) + 1] = letter
            return cls("".join(chars))
        return cls(s)

    @classmethod
    def from_codes(cls, codes) -> ContactMode:
        """Build from four integer codes (``NONE``, ``ROLL``, ``SLIDE``)."""
        inv = {v: c for c, v in _CHARS.items()}
        try:
            return cls("".join(inv[int(c)] for c in codes))
        except (KeyError, TypeError, ValueError):
            raise ValueError(  # noqa: B904
                f"contact mode codes must be four values in {{0, 1, 2}}, got {codes!r}"
            )

    def __str__(self) -> str:
        return self.text

    @property
    def codes(self) -> np.ndarray:
        """Integer codes per link, shape (4,): 0 no contact, 1 rolling, 2 sliding."""
        return np.array([_CHARS[c] for c in self.text], dtype=np.int64)

    @property
    def contacts(self) -> tuple[int, ...]:
        """Links in contact, in link order."""
        return tuple(k for k, c in enumerate(self.text) if c != "-")

    @property
    def n_rolling(self) -> int:
        return self.text.count("R")

    @property
    def n_sliding(self) -> int:
        return self.text.count("S")

    @property
    def type_label(self) -> str:
        """The paper's mode-type name (eq. 35), e.g. ``RR``, ``RS``, ``2SR``."""
        return type_label(self.n_rolling, self.n_sliding)

    @property
    def whole_arm(self) -> bool:
        """Whether a first link (link 0 or 2) touches: a whole-arm contact, beyond the paper's
        fingertip-link grasp."""
        return self.text[0] != "-" or self.text[2] != "-"

    @property
    def paper_name(self) -> str | None:
        """The paper's name (``R1R2`` style) when only second links touch, else None."""
        if self.whole_arm:
            return None
        parts = [f"{self.text[2 * f + 1]}{f + 1}" for f in range(2) if self.text[2 * f + 1] != "-"]
        return "".join(parts) or None

    def with_link(self, link: int, char: str) -> ContactMode:
        """A copy with link ``link`` set to ``char``."""
        chars = list(self.text)
        chars[link] = char
        return ContactMode("".join(chars))


def type_label(n_rolling: int, n_sliding: int) -> str:
    """The paper's label of a mode type: ``RR``, ``RS``, ``2SR``, ``3S``, ``4S`` (eq. 35)."""
    if n_sliding <= 1:
        return "R" * n_rolling + "S" * n_sliding
    return f"{n_sliding}S" + "R" * n_rolling


def mode_types(
    n_theta: int = 4, object_dof: int = 3, rolling_rows: int = 2
) -> list[tuple[int, int]]:
    """Mode types ``(n_R, n_S)`` allowed by the counting conditions (eq. 22-23).

    Conditions: ``n_R + n_S <= n_theta`` (22) and ``object_dof <= rolling_rows n_R + n_S <=
    n_theta`` (23). In space a rolling contact constrains 3 relative velocities and the object has
    6 DOF (eq. 23 as printed); in the plane these are 2 and 3, which gives eq. 34 and, for the
    paper's 4-joint hand, the set {RR, RS, 2SR, 3S, 4S} of eq. 35.

    Args:
        n_theta: Number of hand joints.
        object_dof: Degrees of freedom of the object (3 planar, 6 spatial).
        rolling_rows: Constraint rows of a rolling contact (2 planar, 3 spatial).

    Returns:
        The feasible ``(n_R, n_S)`` pairs, sorted by decreasing ``n_R``, then increasing ``n_S``.
    """
    for name, v in (
        ("n_theta", n_theta),
        ("object_dof", object_dof),
        ("rolling_rows", rolling_rows),
    ):
        if not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    out = []
    for n_r in range(n_theta + 1):
        for n_s in range(n_theta + 1 - n_r):
            if object_dof <= rolling_rows * n_r + n_s <= n_theta:
                out.append((n_r, n_s))
    return sorted(out, key=lambda t: (-t[0], t[1]))


def modes_for_contacts(contacts) -> list[ContactMode]:
    """Every assignment of ``R``/``S`` to the given links (the others ``-``), in a fixed order."""
    contacts = sorted(set(contacts))
    out = []
    for combo in itertools.product("RS", repeat=len(contacts)):
        chars = ["-"] * 4
        for k, c in zip(contacts, combo):
            chars[k] = c
        out.append(ContactMode("".join(chars)))
    return out


# ---------------------------------------------------------------------------- action encoding
#: Number of mode indices of the environment's action: bit ``k`` of an index means "link ``k``
#: slides" (if it is in contact), clear means it rolls.
N_MODES = 16


#: Number of mode indices with releases (``release=True``): ``16 r + b`` releases link ``r - 1``
#: (``r`` in 1..4; ``r = 0`` releases nothing) and applies the slide bits ``b`` to the others.
N_RELEASE_MODES = 5 * N_MODES


def released_link(index: int) -> int | None:
    """The link that index ``index`` releases (``index >= 16``), else None.

    >>> released_link(16 * 4 + 4), released_link(4)
    (3, None)
    """
    r = int(index) // N_MODES
    return None if r == 0 else r - 1


def decode_mode(index: int, contacts: tuple[int, ...]) -> ContactMode:
    """The contact mode of action index ``index`` for the links in contact.

    Bit ``k`` of ``index % 16`` set means link ``k`` slides, clear means it rolls; links not
    in contact are ``-`` whatever their bit. Several indices therefore name the same mode; the
    *canonical* one has the bits of links not in contact clear (:func:`is_canonical`). An index
    ``16 r + b`` with ``r >= 1`` (:data:`N_RELEASE_MODES`, the env's ``release=True``) releases
    link ``r - 1``: it is ``-`` in the mode (docs/modeling.md §4, release and re-grasp).

    >>> str(decode_mode(8, (1, 3))), str(decode_mode(16 * 4 + 4, (1, 2, 3)))
    ('-R-S', '-RS-')
    """
    released = released_link(index)
    chars = ["-"] * 4
    for k in contacts:
        if k != released:
            chars[k] = "S" if (int(index) >> k) & 1 else "R"
    return ContactMode("".join(chars))


def action_index(mode: ContactMode | str, contacts: tuple[int, ...]) -> int:
    """The canonical action index of ``mode`` from the contact set ``contacts``.

    ``mode`` names the links of ``contacts`` (index :func:`mode_index`), or all of them but one,
    which it releases (index ``16 (k + 1) + mode_index(mode)``, :data:`N_RELEASE_MODES`).

    >>> action_index("-R-S", (1, 3)), action_index("-RS-", (1, 2, 3))
    (8, 68)

    Raises:
        ValueError: when ``mode`` names a link outside ``contacts`` or releases more than one.
    """
    mode = ContactMode.parse(mode)
    have = set(mode.contacts)
    left = set(contacts) - have
    if have - set(contacts) or len(left) > 1:
        raise ValueError(
            f"mode {mode} is not reachable from the contacts {sorted(contacts)}: it must name "
            "them all, or all but one (a release)"
        )
    return mode_index(mode) + (N_MODES * (left.pop() + 1) if left else 0)


def mode_index(mode: ContactMode | str) -> int:
    """The canonical action index of a mode (bit k set where link k slides).

    >>> mode_index("-R-S")
    8
    """
    mode = ContactMode.parse(mode)
    return sum(1 << k for k, c in enumerate(mode.text) if c == "S")


def is_canonical(index: int, contacts: tuple[int, ...]) -> bool:
    """Whether ``index`` has the bits of the links not in ``contacts`` clear and, for a release
    index, releases a link of ``contacts`` (whose bit is clear too) but not the last one."""
    released = released_link(index)
    if released is not None and (released not in contacts or len(contacts) < 2):
        return False
    return all(not (int(index) >> k) & 1 for k in range(4) if k not in contacts or k == released)
