"""VirtualHome script lines: parsing, serialising, and turning them into typed actions."""

from embodied.script.parser import ParseIssue, ScriptArg, ScriptLine, format_line, parse_line, parse_script

__all__ = ["ParseIssue", "ScriptArg", "ScriptLine", "format_line", "parse_line", "parse_script"]
