"""The ``encircle`` parser for the command-line page (sphinx-argparse), with the reST
characters of its help texts that would start markup by accident escaped (``|e(t)|`` in
``certify``'s epilog is a norm, not a substitution; ``*.py`` no emphasis); the help texts'
backquotes stay code."""

from __future__ import annotations

import argparse
import re

_MARKUP = re.compile(r"([\\*|])")


def _escape(text: str | None) -> str | None:
    return None if text is None else _MARKUP.sub(r"\\\1", text)


def _walk(parser: argparse.ArgumentParser) -> None:
    parser.description, parser.epilog = _escape(parser.description), _escape(parser.epilog)
    for action in parser._actions:
        if action.help not in (None, argparse.SUPPRESS):
            action.help = _escape(action.help)
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                choice.help = _escape(choice.help)
            for sub in dict.fromkeys(action.choices.values()):
                _walk(sub)


def parser() -> argparse.ArgumentParser:
    """:func:`analysis.cli.build_parser`, its help texts escaped for reST."""
    from analysis.cli import build_parser

    built = build_parser()
    _walk(built)
    return built
