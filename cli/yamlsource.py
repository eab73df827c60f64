"""YAML loading that remembers where every key is, so errors can name the line."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

Location = tuple[Any, ...]


class ConfigError(Exception):
    """A problem with the user's input, reported as one paragraph (exit code 2)."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


@dataclass(frozen=True)
class Source:
    """The parsed document of a config file and the line of each key path."""

    path: Path
    data: Any
    lines: dict[Location, int]

    def line_of(self, loc: Location) -> int | None:
        """Line (1-based) of the deepest existing prefix of ``loc``."""
        for end in range(len(loc), -1, -1):
            line = self.lines.get(tuple(loc[:end]))
            if line is not None:
                return line
        return None

    def where(self, loc: Location) -> str:
        """``file:line: key.path`` for a message."""
        line = self.line_of(loc)
        place = f"{self.path}:{line}" if line else f"{self.path}"
        return f"{place}: {format_loc(loc)}" if loc else place


def format_loc(loc: Location) -> str:
    """('objects', 0, 'params', 'iterations') -> objects[0].params.iterations"""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


MAX_VALUES = 200_000  # a config expanding past this (YAML aliases of aliases) is refused


def _expanded_size(node: yaml.Node, memo: dict[int, int]) -> int:
    """How many values the document holds once aliases are expanded (memoised, so it is cheap)."""
    key = id(node)
    if key not in memo:
        memo[key] = 1  # a cycle counts once
        if isinstance(node, yaml.MappingNode):
            memo[key] = 1 + sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
        elif isinstance(node, yaml.SequenceNode):
            memo[key] = 1 + sum(_expanded_size(v, memo) for v in node.value)
    return memo[key]


def _walk(node: yaml.Node, loc: Location, lines: dict[Location, int], path: Path) -> None:
    if isinstance(node, yaml.MappingNode):
        first: dict[Any, int] = {}
        for key_node, value_node in node.value:
            line = key_node.start_mark.line + 1
            if key_node.value in first:
                where = format_loc(loc + (key_node.value,))
                raise ConfigError(f"{path}:{line}: {where}: duplicate key {key_node.value!r} (first given on line {first[key_node.value]}); give each key once.")
            first[key_node.value] = line
            child = loc + (key_node.value,)
            lines[child] = line
            _walk(value_node, child, lines, path)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[loc + (i,)] = item.start_mark.line + 1
            _walk(item, loc + (i,), lines, path)


def load_source(path: str | Path) -> Source:
    """Read and parse a YAML config with ``yaml.safe_load`` semantics; ConfigError on any problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such config file.") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read the config file ({exc}).") from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        size = 0 if node is None else _expanded_size(node, {})
        if size > MAX_VALUES:
            raise ConfigError(f"{path}: the config expands to {size:,} values (YAML aliases repeating aliases); natsim refuses more than {MAX_VALUES:,}.")
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"{path}{line}: invalid YAML: {problem}.") from None
    lines: dict[Location, int] = {(): 1}
    if node is not None:
        _walk(node, (), lines, path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:1: the config must be a YAML mapping (keys like scene, objects, render), not {type(data).__name__}.")
    return Source(path, data, lines)
