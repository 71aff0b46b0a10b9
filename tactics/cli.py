"""Command lines from dataclasses: each field becomes an option whose --help is the field's docstring.

A dataclass checks its own values in __post_init__ (raising ValueError); parse_into turns that into argparse's
usage error (exit status 2), so a bad budget never starts a run.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import re
import textwrap
from pathlib import Path


def field_docs(cls) -> dict[str, str]:
    """{field: the string literal written under it} for a dataclass defined in a source file."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs: dict[str, str] = {}
    for node, after in zip(body, body[1:], strict=False):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(after, ast.Expr) \
                and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str):
            docs[node.target.id] = after.value.value.strip()
    return docs


class DefaultsHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """--help with every option's default, except where there is none to show (None, or a required option)."""

    def _get_help_string(self, action):
        if action.default is None or action.default is argparse.SUPPRESS:
            return action.help
        return super()._get_help_string(action)


def parser_for(cls, description: str, choices: dict[str, tuple] | None = None,
               prog: str | None = None) -> argparse.ArgumentParser:
    """An ArgumentParser with one --option per field of the dataclass cls (bool fields are flags); prog names the
    command in the usage line (e.g. "python -m tactics.train")."""
    parser = argparse.ArgumentParser(prog=prog, description=description,
                                     formatter_class=DefaultsHelpFormatter)
    docs, choices = field_docs(cls), choices or {}
    for f in dataclasses.fields(cls):
        name = "--" + f.name.replace("_", "-")
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        # a required option shows no "(default: None)"
        default = argparse.SUPPRESS if required else (
            f.default if f.default is not dataclasses.MISSING else f.default_factory())
        kind = f.type if isinstance(f.type, type) else {"int": int, "float": float, "str": str,
                                                        "bool": bool}.get(str(f.type), str)
        if kind is bool:
            parser.add_argument(name, action=argparse.BooleanOptionalAction, default=default, help=docs.get(f.name))
        else:
            parser.add_argument(name, type=kind, default=default, required=required, help=docs.get(f.name),
                                choices=choices.get(f.name))
    return parser


def parse_into(cls, description: str, argv: list[str] | None = None, choices: dict[str, tuple] | None = None,
               prog: str | None = None):
    """Parse argv into an instance of the dataclass cls; a value it refuses is a usage error naming the option."""
    parser = parser_for(cls, description, choices, prog)
    args = parser.parse_args(argv)
    try:
        return cls(**vars(args))
    except ValueError as error:
        parser.error(str(error))


def require(condition: bool, option: str, rule: str, value) -> None:
    """A ValueError "--option must be <rule>, got <value>" unless condition holds (for __post_init__ checks)."""
    if not condition:
        raise ValueError(f"--{option.replace('_', '-')} must be {rule}, got {value!r}")


def parse_numbers(text: str, option: str) -> list[int]:
    """"0-4" -> [0, 1, 2, 3, 4]; "1,3,7", "0-1,5" and "2" as written; anything else (a range that runs backwards,
    a number named twice) a ValueError naming --option."""
    numbers: list[int] = []
    for part in text.split(","):
        match = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not match:
            raise ValueError(f"--{option} must be numbers like 0-4 or 1,3,7, got {text!r}")
        first, last = int(match[1]), int(match[2] if match[2] is not None else match[1])
        if last < first:
            raise ValueError(f"--{option} range {part.strip()!r} runs backwards; write {last}-{first}")
        numbers += range(first, last + 1)
    if len(set(numbers)) != len(numbers):
        raise ValueError(f"--{option} names a number twice: {text!r}")
    return numbers


def parse_named_paths(text: str, option: str) -> dict[str, str]:
    """"a=runs/a/model.pt,b=runs/b/model.pt" -> {name: path}, each path an existing file; else a ValueError
    naming --option."""
    named: dict[str, str] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, sep, path = part.partition("=")
        if not sep or not name or not path:
            raise ValueError(f"--{option} must be NAME=PATH[,NAME=PATH...], got {part!r}")
        if not Path(path).is_file():
            raise ValueError(f"--{option} {name}: no checkpoint file at {path}")
        named[name] = path
    return named
