"""A YAML document as a tree of nodes with their lines, composed safely: depth, size and tag limits.

PyYAML's safe loader composes the text, refusing nesting beyond MAX_DEPTH while it recurses; the
composed nodes then become :class:`Node` values that keep the line and dotted key of every value,
refusing tags (only plain mappings, sequences, strings, numbers, booleans and nulls pass, with
``<<`` merge keys), alias cycles and alias bombs of more than MAX_VALUES values. Every problem,
a YAML syntax error included, is a :class:`~tscenv.errors.SpecError` with file and line. The node
helpers at the end (:func:`_plain`, :func:`_child`, :func:`_joined_key`, :func:`_kind`) serve the
messages of the scenario reader in :mod:`tscenv.spec.loader`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any as AnyValue

import yaml

from tscenv.errors import SpecError
from tscenv.spec.limits import MAX_YAML_DEPTH, MAX_YAML_VALUES

_YAML = "tag:yaml.org,2002:"
_PLAIN_TAGS = {_YAML + t for t in ("map", "seq", "str", "int", "float", "bool", "null")}
_KEY_TAGS = {_YAML + t for t in ("str", "int", "float")}
_MERGE_TAG = _YAML + "merge"

MAX_VALUES = MAX_YAML_VALUES
""" Most values a scenario may expand to through aliases (``tscenv.spec.limits``) """
MAX_DEPTH = MAX_YAML_DEPTH
""" Deepest nesting of mappings and lists a scenario may use (``tscenv.spec.limits``) """


@dataclass(frozen=True, slots=True)
class Node:
    """A YAML value with where it came from."""

    value: AnyValue
    """ dict[str, Node], list[Node] or a scalar """
    line: int
    """ 1-based line (of the key, for a mapping's value) """
    key: str
    """ Dotted key path, e.g. ``actors.ego.params.wheelbase`` """


class _TooDeep(Exception):
    """Nesting beyond MAX_DEPTH, met by :class:`_DepthLoader` at ``line`` (1-based)."""

    def __init__(self, line: int) -> None:
        self.line = line


class _DepthLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing nesting beyond MAX_DEPTH (with its line) while composing.

    The composer recurses once per level, so without this a deep file ends in a RecursionError
    that names no line.
    """

    depth = 0

    def compose_node(self, parent: yaml.Node | None, index: yaml.Node | int | None) -> yaml.Node:
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH + 1:
                event = self.peek_event()  # type: ignore[no-untyped-call]
                raise _TooDeep(event.start_mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


def _compose(text: str, source: str) -> Node:
    """The YAML ``text`` (read from ``source``) as a tree of :class:`Node`.

    Raises:
        SpecError: The text is empty or not YAML, nests too deeply, holds a tag, a duplicate or
            non-name key, an alias cycle or too many values; the message names ``source``
            and, where known, the line.
    """
    try:
        root = yaml.compose(text, Loader=_DepthLoader)
    except _TooDeep as exc:
        raise SpecError(
            f"the YAML nests too deeply (a scenario nests at most {MAX_DEPTH} levels)",
            file=source,
            line=exc.line,
        ) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow (NUL, controls)
        line = text.count("\n", 0, exc.position) + 1
        raise SpecError(
            f"not valid YAML: character {_char(exc.character)} is not allowed in a YAML file "
            "(NUL and other control characters are not); remove it",
            file=source,
            line=line,
        ) from None
    except yaml.YAMLError as exc:
        raise SpecError(_yaml_problem(exc), file=source, line=_line(exc, "problem_mark")) from None
    except RecursionError:
        raise SpecError(
            f"the YAML nests too deeply (a scenario nests at most {MAX_DEPTH} levels)", file=source
        ) from None
    if root is None:
        raise SpecError(
            "the scenario file is empty; see tscenv/data/scenarios/ for examples", file=source
        )
    return _Composer(source).convert(root, "", root.start_mark.line + 1, 0)


class _Composer:
    """Converts composed YAML nodes to :class:`Node`, refusing tags, cycles and alias bombs."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.constructor = yaml.SafeLoader("")
        self.count = 0
        self.open: set[int] = set()
        """ ids of the collections being converted: meeting one again is an alias cycle """

    def error(self, message: str, line: int, key: str) -> SpecError:
        return SpecError(message, file=self.source, line=line, key=key or None)

    def convert(self, node: yaml.Node, key: str, line: int, depth: int) -> Node:
        self.check_budget(line, key, depth)
        self.check_tag(node, line, key)
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, key, line)
        if id(node) in self.open:
            raise self.error("an alias refers to a value that contains it (a cycle)", line, key)
        self.open.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return Node(self.sequence(node, key, depth), line, key)
            assert isinstance(node, yaml.MappingNode)  # the composer makes only these three kinds
            return Node(self.mapping(node, key, depth), line, key)
        finally:
            self.open.discard(id(node))

    def check_budget(self, line: int, key: str, depth: int) -> None:
        """Count one more value, refusing more than MAX_VALUES or nesting beyond MAX_DEPTH."""
        self.count += 1
        if self.count > MAX_VALUES:
            raise self.error(
                f"the scenario expands to more than {MAX_VALUES} values through aliases; "
                "use fewer nested aliases",
                line,
                key,
            )
        if depth > MAX_DEPTH:
            where = key if len(key) <= 40 else key[:40] + "..."
            raise self.error(f"nests deeper than {MAX_DEPTH} levels", line, where)

    def scalar(self, node: yaml.ScalarNode, key: str, line: int) -> Node:
        """A scalar's Python value, as the safe loader constructs it."""
        if node.tag == _MERGE_TAG:  # '<<' outside a key is plain text
            return Node(node.value, line, key)
        try:
            return Node(self.constructor.construct_object(node), line, key)
        except (yaml.YAMLError, ValueError, OverflowError) as exc:
            raise self.error(f"cannot read value {node.value!r}: {exc}", line, key) from None

    def sequence(self, node: yaml.SequenceNode, key: str, depth: int) -> list[Node]:
        """A sequence's items, each keyed by its index (``key[i]``)."""
        return [
            self.convert(v, f"{key}[{i}]", v.start_mark.line + 1, depth + 1)
            for i, v in enumerate(node.value)
        ]

    def mapping(self, node: yaml.MappingNode, key: str, depth: int) -> dict[str, Node]:
        out: dict[str, Node] = {}
        merged: dict[str, Node] = {}
        first: dict[str, int] = {}
        for k, v in node.value:
            k_line = k.start_mark.line + 1
            if k.tag == _MERGE_TAG:
                self.merge(v, merged, key, k_line, depth)
                continue
            name = self.key_name(k, key)
            if name in out:
                raise self.error(
                    f"duplicate key {name!r} (first at line {first[name]}); remove one of them",
                    k_line,
                    key,
                )
            first[name] = k_line
            out[name] = self.convert(v, f"{key}.{name}" if key else name, k_line, depth + 1)
        for name, value in merged.items():
            out.setdefault(name, value)
        return out

    def merge(self, v: yaml.Node, merged: dict[str, Node], key: str, line: int, depth: int) -> None:
        """Add the keys of the mappings a ``<<`` merges (``v``) to ``merged``; the first wins."""
        sources = v.value if isinstance(v, yaml.SequenceNode) else [v]
        for s in sources:
            if not isinstance(s, yaml.MappingNode):
                raise self.error(
                    "'<<' merges mappings: write '<<: *anchor', the anchor on a mapping",
                    line,
                    key,
                )
            for name, value in self.convert(s, key, line, depth + 1).value.items():
                merged.setdefault(name, value)

    def key_name(self, k: yaml.Node, key: str) -> str:
        line = k.start_mark.line + 1
        self.check_tag(k, line, key)
        if isinstance(k, yaml.ScalarNode) and k.tag in _KEY_TAGS:
            return str(self.constructor.construct_object(k))
        if isinstance(k, yaml.ScalarNode) and k.value:
            kind = {"bool": "boolean", "null": "null (no value)"}.get(k.tag.removeprefix(_YAML))
            message = f"key {k.value!r} reads as a {kind or k.tag}; quote it"
        else:
            message = "mapping keys must be names (write name: value)"
        raise self.error(message, line, key)

    def check_tag(self, node: yaml.Node, line: int, key: str) -> None:
        if node.tag in _PLAIN_TAGS or (
            node.tag == _MERGE_TAG and isinstance(node, yaml.ScalarNode)
        ):
            return
        if node.tag == _YAML + "timestamp":
            raise self.error(f"{node.value!r} reads as a date; quote it if it is text", line, key)
        tag = "!!" + node.tag.removeprefix(_YAML) if node.tag.startswith(_YAML) else node.tag
        raise self.error(
            f"YAML tag {tag!r} is refused: a scenario holds only plain values (mappings, lists, "
            "strings, numbers, booleans); remove the tag",
            line,
            key,
        )


def _line(exc: yaml.YAMLError, mark: str) -> int | None:
    where = getattr(exc, mark, None)
    return where.line + 1 if where is not None else None


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """Say what the YAML parser found wrong, with where the enclosing construct began."""
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    if context and problem.startswith("but "):
        problem = f"{context}, {problem}"
    elif context:
        started = _line(exc, "context_mark")
        problem += f" ({context}{f' that starts at line {started}' if started else ''})"
    if "'\\t'" in problem:
        problem += "; indent with spaces, not tabs"
    if "another document" in problem:
        problem += "; a scenario is one YAML document: remove the '---'"
    return f"not valid YAML: {problem}"


def _char(character: int | str) -> str:
    """A character for a message: its code point, as YAML names it (``#x0000``)."""
    code = ord(character) if isinstance(character, str) else int(character)
    return f"#x{code:04x}"


def _plain(node: Node) -> AnyValue:
    """The plain Python value of a node (for messages)."""
    if isinstance(node.value, dict):
        return {k: _plain(v) for k, v in node.value.items()}
    if isinstance(node.value, list):
        return [_plain(v) for v in node.value]
    return node.value


def _child(node: Node, key: str | None) -> Node | None:
    """The child of mapping ``node`` at ``key`` (None without a key, a mapping or a child)."""
    child = node.value.get(key) if key and isinstance(node.value, dict) else None
    return child if isinstance(child, Node) else None


def _joined_key(outer: str, inner: str | None) -> str | None:
    """The dotted key of ``inner`` below ``outer``, or whichever of them is given."""
    return f"{outer}.{inner}" if inner and outer else (inner or outer)


def _kind(value: AnyValue) -> str:
    if isinstance(value, Node):
        value = _plain(value)
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"the list {value!r}" if len(repr(value)) <= 40 else "a list"
    if value is None:
        return "nothing (an empty value)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the text {value!r}"
    return f"{type(value).__name__} {value!r}"
