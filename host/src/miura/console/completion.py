"""Completion at the console from the tables the rest of the stack uses: command names from the
CLI's parsers and the generated protocol tables (miura.protocol.generated), then a CLI command's
options and choices, or a protocol command's `argument=` names and enum values."""

from __future__ import annotations

import argparse
from collections.abc import Iterable

from prompt_toolkit.completion import CompleteEvent, Completer, Completion
from prompt_toolkit.document import Document

from miura.console.lines import BUILTINS
from miura.protocol.generated import COMMANDS, CONFIG_FIELDS


def cli_words(p: argparse.ArgumentParser) -> list[str]:
    """The options and the positional choices of a CLI command's parser."""
    words: list[str] = []
    for action in p._actions:  # argparse keeps no public list of its arguments
        words += [o for o in action.option_strings if o.startswith("--")]
        if action.choices is not None and not action.option_strings:
            words += [str(c) for c in action.choices]
    return words


def proto_words(cmd: str) -> list[str]:
    words: list[str] = []
    for arg in COMMANDS.get(cmd, {}).get("args", []):
        words.append(f"{arg['name']}=")
        words += [f"{arg['name']}={v}" for v in arg.get("values", [])]
    if cmd == "config_set":
        words += [f"{f['name']}=" for f in CONFIG_FIELDS] + ["servo="]
    return words


class ConsoleCompleter(Completer):
    def __init__(self, commands: dict[str, argparse.ArgumentParser]) -> None:
        self.commands = commands
        self.names = sorted(set(commands) | set(COMMANDS) | set(BUILTINS))

    def words_for(self, head: str, before: list[str]) -> list[str]:
        if head in self.commands:
            words = cli_words(self.commands[head])
            if head == "config" and "set" in before:
                words += [f"{f['name']}=" for f in CONFIG_FIELDS] + ["servo="]
            return words
        if head == "help":
            return self.names
        return proto_words(head)

    def get_completions(self, document: Document, complete_event: CompleteEvent) -> Iterable[Completion]:
        text = document.text_before_cursor
        if text.lstrip().startswith("{"):
            return
        parts = text.split()
        current = "" if not parts or text.endswith(" ") else parts[-1]
        done = parts if current == "" else parts[:-1]
        candidates = self.names if not done else self.words_for(done[0], done[1:])
        for word in candidates:
            if word.startswith(current) and word not in done:
                yield Completion(word, start_position=-len(current))
