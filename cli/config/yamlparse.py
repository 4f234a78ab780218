"""The config's YAML front end: plain YAML in, data plus the line of every key out.

Only plain YAML is read (``yaml.SafeLoader``); tags such as ``!!python/object`` are
refused, and so are duplicate keys and more than one document. The line of each key is
recorded before construction (which flattens ``<<`` merges), so that the schema's
messages can name ``cfg.yaml:4: depth``. PyYAML's errors become one-line messages.
"""

from __future__ import annotations

from typing import Any

import yaml

from circlesub.config.yamlfile import KeyLines, YamlDocument, show, show_place
from circlesub.errors import ConfigError, cut_echoes

#: How deep key lines are recorded (``polylines.ID.end_conditions.end.type``).
_LINE_DEPTH = 5


class _Loader(yaml.SafeLoader):
    """SafeLoader whose construction failures carry the YAML line.

    The safe constructors raise plain ValueError and friends on odd scalars
    (``2001-13-45``, an integer of 5000 digits, ``!!int x``); those become
    ConstructorErrors marked at the offending node.
    """

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except (yaml.YAMLError, RecursionError):
            raise
        except Exception as e:  # any failure of the parser on untrusted text is bad YAML
            problem = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise yaml.constructor.ConstructorError(None, None, problem, node.start_mark) from e


def read_yaml(path: str | None, text: str | None = None) -> YamlDocument:
    """Read the config file ``path`` (or ``text``, named ``path`` or ``<config>``).

    Raises
    ------
    ConfigError
        Unreadable file, not UTF-8, or invalid YAML, naming the file and line.
    """
    name = path if path is not None else "<config>"
    if text is None:
        from circlesub.io.readers.source import read_config_bytes

        raw = read_config_bytes(name)  # refuses over 1 MiB (-c /dev/zero), as it reads
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            line = raw.count(b"\n", 0, e.start) + 1
            raise ConfigError("config is not UTF-8 text", f"{name}:{line}") from None
    root, lines, data = parse_yaml(text, name)
    return YamlDocument(name, root, lines, data)


def parse_yaml(text: str, name: str) -> tuple[yaml.Node | None, KeyLines, Any]:
    """The root node, the line of each key (by path), and the data of the one document."""
    try:
        loader = _Loader(text)
    except yaml.YAMLError as e:  # the reader checks for unprintable characters at once
        raise _yaml_error(e, name, text) from None
    try:
        root = loader.get_single_node()
        lines = _key_lines(root, name)  # before construction, which flattens `<<` merges
        data = None if root is None else loader.construct_document(root)
    except yaml.YAMLError as e:
        raise _yaml_error(e, name, text) from None
    except RecursionError:
        raise ConfigError("invalid YAML: nested too deeply", name) from None
    finally:
        loader.dispose()
    return root, lines, data


def _yaml_error(e: yaml.YAMLError, name: str, text: str) -> ConfigError:
    if isinstance(e, yaml.reader.ReaderError):
        line = text.count("\n", 0, e.position) + 1
        char = f"#x{e.character:04x}" if isinstance(e.character, int) else repr(e.character)
        return ConfigError(f"invalid YAML: unacceptable character {char}", f"{name}:{line}")
    if not isinstance(e, yaml.MarkedYAMLError):
        return ConfigError(f"invalid YAML: {e}", name)
    problem = e.problem or ""
    context = e.context or ""
    tag = "could not determine a constructor for the tag "
    if problem.startswith(tag):
        shown = problem[len(tag) :].strip("'").replace("tag:yaml.org,2002:", "!!")
        problem = (
            f"tag {shown} is not allowed; a config holds only plain mappings, lists, "
            "strings, numbers and booleans"
        )
    elif "integer string conversion" in problem:  # Python's 4300-digit limit
        problem = "integer with too many digits"
    elif context.startswith("while"):
        problem = f"{problem} ({context})"
    elif context:
        problem = f"{context}, {problem}"
    mark = e.problem_mark or e.context_mark
    where = f"{name}:{mark.line + 1}" if mark else name
    return ConfigError(f"invalid YAML: {cut_echoes(problem)}", where)  # a tag, an alias


def _key_lines(root: yaml.Node | None, name: str) -> KeyLines:
    """Line of each key, by path; refuses duplicate keys (PyYAML keeps the last).

    Aliases may share a node or loop back to one, so each node is walked once, by the
    first path that reaches it; ``<<`` merges are walked last, so a mapping's own keys
    and an anchor's own place win over a merge.
    """
    lines: KeyLines = {}
    Item = tuple[yaml.Node | None, tuple[str, ...]]
    stack: list[Item] = [(root, ())]
    merges: list[Item] = []
    seen: set[int] = set()
    seen_merges: set[tuple[int, tuple[str, ...]]] = set()
    while stack or merges:
        merged = not stack
        node, parts = stack.pop() if stack else merges.pop()
        if not isinstance(node, yaml.MappingNode) or len(parts) > _LINE_DEPTH:
            continue
        if merged:  # a merged mapping gives its keys to every mapping merging it
            if (id(node), parts) in seen_merges:
                continue
            seen_merges.add((id(node), parts))
        elif id(node) in seen:
            continue
        seen.add(id(node))
        first: dict[str, int] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *base` or `<<: [*a, *b]`
                bases = (
                    value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                )
                merges.extend((m, parts) for m in bases)
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                continue
            key, line = key_node.value, key_node.start_mark.line + 1
            if key in first:
                raise ConfigError(
                    f"duplicate key {show(key)} (first on line {first[key]})",
                    f"{name}:{line}: {show_place((*parts, key))}",
                )
            first[key] = line
            lines.setdefault((*parts, key), line)
            stack.append((value_node, (*parts, key)))
    return lines
