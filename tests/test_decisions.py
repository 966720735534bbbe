"""docs/decisions.md defines every decision the code and the docs cite.

A citation is the word *decisions* followed by codes, ranges within one section, section letters
or lists of them (``decisions A10``, ``decisions C1-C7``, ``decisions E2-E5, F1-F3, N8``,
``decisions G6/G7``, ``decisions G``, ``decisions B-F``, ``docs/decisions.md`` section H), or a
link to an entry's anchor (``decisions.md#b6``): the style docs/decisions.md documents. An entry
is a heading ``### <a id="b6"></a>B6. Title`` with its four parts.
"""

from __future__ import annotations

import dataclasses
import re
from collections import defaultdict
from pathlib import Path

import pytest

from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.methods import make_method
from conevo.registry import method_names

ROOT = Path(__file__).resolve().parents[1]
DECISIONS = ROOT / "docs" / "decisions.md"
#: Where citations are looked for (this file holds deliberately wrong ones, so it is left out).
SCANNED = ("conevo", "docs", "scripts", "tests", "README.md")
SUFFIXES = (".py", ".md", ".toml")

#: One cited item: a code (A10), a range (C1-C7, A9-A11), a section (G) or sections (B-F).
_ITEM = r"[A-Z](?:\d{1,2}(?:[-–][A-Z]?\d{1,2})?|[-–][A-Z])?(?![\w-])"
_SEP = r"(?:\s*[,/]\s*|\s+and\s+)"
CITATION = re.compile(rf"\b[Dd]ecisions(?:\.md)?`{{0,2}}(?:\s+section)?\s+"
                      rf"({_ITEM}(?:{_SEP}{_ITEM})*)")
#: What a plain grep for a citation finds; each such place must parse as a citation.
GREP = re.compile(r"\b[Dd]ecisions\s+[A-Z][0-9]")
LINK = re.compile(r"decisions\.md#([\w-]+)")
LOCAL_LINK = re.compile(r"\]\(#([\w-]+)\)")
HEADING = re.compile(r"^(#{2,3}) (.*)$", re.M)
ANCHORED = re.compile(r'<a id="([\w-]+)"></a>(.*)')
CODE_TITLE = re.compile(r"([A-Z])(\d*)\. \S")
#: An option named in the doc (upper-case names such as ``task.NAME`` are placeholders).
OPTION = re.compile(r"`(run|task|cone2|neat)\.([a-z_]+)")
PARTS = ("**Paper.**", "**Decision.**", "**Evidence.**", "**Option.**")


def expand(item: str) -> tuple[set[str], set[str]]:
    """The decision codes and the section letters one cited item names."""
    if m := re.fullmatch(r"([A-Z])[-–]([A-Z])", item):
        return set(), {chr(c) for c in range(ord(m[1]), ord(m[2]) + 1)}
    if re.fullmatch(r"[A-Z]", item):
        return set(), {item}
    m = re.fullmatch(r"([A-Z])(\d+)(?:[-–]([A-Z]?)(\d+))?", item)
    letter, low = m[1], int(m[2])
    high = low if m[4] is None else int(m[4])
    if (m[3] and m[3] != letter) or high < low:
        raise ValueError(f"range {item} must stay within one section and run upwards")
    return {f"{letter}{n}" for n in range(low, high + 1)}, set()


def citations(text: str) -> tuple[set[str], set[str]]:
    """Codes and sections cited in ``text``."""
    codes: set[str] = set()
    sections: set[str] = set()
    for m in CITATION.finditer(text):
        for item in re.split(_SEP, m[1]):
            c, s = expand(item)
            codes |= c
            sections |= s
    return codes, sections


def scanned_files() -> list[Path]:
    files = []
    for name in SCANNED:
        path = ROOT / name
        found = [path] if path.is_file() else sorted(path.rglob("*"))
        files += [f for f in found if f.suffix in SUFFIXES and f != Path(__file__).resolve()]
    return files


def where(path: Path, text: str, pos: int) -> str:
    return f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, pos) + 1}"


def repository_citations() -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    """Every cited code and section, with the places that cite it."""
    codes, sections = defaultdict(list), defaultdict(list)
    for path in scanned_files():
        text = path.read_text(encoding="utf-8")
        for m in CITATION.finditer(text):
            c, s = citations(m[0])
            for code in c:
                codes[code].append(where(path, text, m.start()))
            for letter in s:
                sections[letter].append(where(path, text, m.start()))
    return codes, sections


def defined() -> tuple[dict[str, str], set[str], set[str]]:
    """The entries of docs/decisions.md (code -> body), its section letters and its anchors."""
    text = DECISIONS.read_text(encoding="utf-8")
    entries: dict[str, str] = {}
    sections: set[str] = set()
    anchors: set[str] = set()
    heads = list(HEADING.finditer(text))
    for k, head in enumerate(heads):
        m = ANCHORED.fullmatch(head[2])
        assert m, f"docs/decisions.md: heading {head[0]!r} lacks its <a id> anchor"
        anchor, title = m[1], m[2]
        assert anchor not in anchors, f"docs/decisions.md: anchor {anchor!r} twice"
        anchors.add(anchor)
        code = CODE_TITLE.match(title)
        if code is None:
            continue
        name = code[1] + code[2]
        assert anchor == name.lower(), f"docs/decisions.md: {name} has the anchor {anchor!r}"
        assert (len(head[1]) == 3) == bool(code[2]), (
            f"docs/decisions.md: {name} must be a {'###' if code[2] else '##'} heading")
        if code[2]:
            end = heads[k + 1].start() if k + 1 < len(heads) else len(text)
            entries[name] = text[head.end():end]
        else:
            sections.add(name)
    return entries, sections, anchors


def test_the_parser_reads_every_citation_style():
    text = ("(decisions A9-A11, I1-I2) decisions G6/G7 Decisions J1–J3 (decisions G, F5)\n"
            "decisions B-F: ... ``docs/decisions.md`` section H, decisions D3 and N3; the\n"
            "decisions\n    E4 wrap; the small random decisions of a generation; decisions In")
    codes, sections = citations(text)
    assert codes == {"A9", "A10", "A11", "I1", "I2", "G6", "G7", "J1", "J2", "J3", "F5", "D3",
                     "N3", "E4"}
    assert sections == {"G", "B", "C", "D", "E", "F", "H"}
    with pytest.raises(ValueError, match="C3-D4"):
        citations("decisions C3-D4")
    with pytest.raises(ValueError, match="G7-G2"):
        citations("decisions G7-G2")


def test_every_place_a_grep_finds_parses_as_a_citation():
    for path in scanned_files():
        text = path.read_text(encoding="utf-8")
        starts = {m.start() for m in CITATION.finditer(text)}
        for m in GREP.finditer(text):
            assert m.start() in starts, (f"{where(path, text, m.start())}: a citation this "
                                         "test cannot read; use a style of docs/decisions.md")


def test_every_cited_decision_is_defined():
    entries, sections, _ = defined()
    codes, letters = repository_citations()
    assert codes, "no citation found: the scan or the pattern is broken"
    missing = [f"{code} ({', '.join(codes[code])})" for code in sorted(set(codes) - set(entries))]
    assert not missing, "docs/decisions.md does not define " + "; ".join(missing)
    missing = [f"{s} ({', '.join(letters[s])})" for s in sorted(set(letters) - sections)]
    assert not missing, "docs/decisions.md has no section " + "; ".join(missing)


def test_every_link_to_an_entry_resolves():
    _, _, anchors = defined()
    for path in scanned_files():
        text = path.read_text(encoding="utf-8")
        links = list(LINK.finditer(text))
        if path == DECISIONS:
            links += LOCAL_LINK.finditer(text)
        for m in links:
            assert m[1] in anchors, f"{where(path, text, m.start())}: no anchor #{m[1]}"


def test_entries_are_numbered_headings_with_every_part():
    entries, sections, _ = defined()
    by_section = defaultdict(list)
    for code in entries:
        by_section[code[0]].append(int(code[1:]))
    for letter, numbers in by_section.items():
        assert letter in sections, f"docs/decisions.md: {letter}{numbers[0]} lacks section {letter}"
        assert numbers == list(range(1, len(numbers) + 1)), (
            f"docs/decisions.md: section {letter} numbers its entries {numbers}")
    for code, body in entries.items():
        lacking = [p for p in PARTS if p not in body]
        assert not lacking, f"docs/decisions.md: {code} lacks {', '.join(lacking)}"


def current_values() -> dict[str, dict[str, object]]:
    """Every option a profile takes, by section, at its value in the ``smoke`` profile."""
    profile = load_profile("smoke")
    values: dict[str, dict[str, object]] = {}
    for method in method_names():
        joined = make_method(resolve(profile, method, 1, 0))
        config = dataclasses.asdict(joined.config())
        values[method] = {**config, **config.pop("breeding", {}), **joined.join_options()}
    cfg = resolve(profile, method_names()[0], 1, 0)
    values["task"] = {k: tuple(v) if isinstance(v, list) else v
                      for k, v in cfg.task.to_dict().items()}
    values["run"] = cfg.to_dict()["run"]
    return values


def test_every_option_named_is_accepted_by_a_profile():
    text = DECISIONS.read_text(encoding="utf-8")
    named = {(m[1], m[2]) for m in OPTION.finditer(text)}
    assert named, "docs/decisions.md names no option"
    values = current_values()
    profile = load_profile("smoke")
    for section, name in sorted(named):
        assert name in values[section], f"docs/decisions.md names {section}.{name}: no such option"
        method = section if section in method_names() else "cone2"
        changed = apply_overrides(profile, {f"{section}.{name}": values[section][name]})
        resolve(changed, method, 1, 0)  # raises ValueError naming a key the profile refuses
