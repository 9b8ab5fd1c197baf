#!/usr/bin/env python3
"""Writes bash and zsh completion scripts for a tool from its --help.

Usage: completions.py NAME BINARY BASH_OUT ZSH_OUT

The tools print CLI11's help (mgbench its own usage in the same shape): one
option per line, "-h,--help  description" or "--method TEXT:{a,b}=a  ...",
and a "Subcommands:" section, each subcommand with its own --help. Options
whose value is text complete file names, choices complete their values,
numbers nothing.
"""
import os
import re
import subprocess
import sys

CHOICES = re.compile(r"\{([^}]*)\}")
PATH_TYPES = ("TEXT", "FILE", "DIR", "PATH", "PEM")


class Option:
    def __init__(self, names, value_type, help_text):
        self.names = names
        self.value_type = value_type  # "" for a flag
        self.help = help_text
        found = CHOICES.search(value_type)
        self.choices = found.group(1).split(",") if found else []

    def completes_paths(self):
        return not self.choices and any(t in self.value_type for t in PATH_TYPES)


def parse_help(text):
    """Returns (options, {subcommand: description}) of one --help text."""
    options, subcommands, section = [], {}, ""
    for line in text.splitlines():
        if line and not line[0].isspace():
            section = line.strip().rstrip(":").lower()
            continue
        fields = re.split(r"\s{2,}", line.strip())
        head = fields[0]
        help_text = fields[1] if len(fields) > 1 else ""
        if head.startswith("-"):
            names_part, _, value_type = head.partition(" ")
            names = [n for n in names_part.split(",") if n.startswith("-")]
            options.append(Option(names, value_type.strip(), help_text))
        elif section == "subcommands" and head:
            subcommands[head] = help_text
        elif head and options and not options[-1].help:
            # CLI11 puts the description of a long option on the next line.
            options[-1].help = head
    return options, subcommands


def run_help(binary, *args):
    done = subprocess.run([binary, *args, "--help"], capture_output=True,
                          text=True, check=False)
    return done.stdout or done.stderr


def words(options):
    return " ".join(n for o in options for n in o.names)


def bash_script(name, global_options, commands):
    fn = "_mg_" + name.replace("-", "_")
    value_cases = {}
    for o in global_options + [o for opts, _ in commands.values() for o in opts]:
        if not o.value_type:
            continue
        if o.choices:
            action = 'COMPREPLY=($(compgen -W "%s" -- "$cur"))' % " ".join(
                o.choices)
        elif o.completes_paths():
            action = 'COMPREPLY=($(compgen -f -- "$cur"))'
        else:
            action = ":"
        for n in o.names:
            value_cases.setdefault(n, action)
    lines = [
        "# bash completion for %s, generated from its --help by "
        "cmake/completions.py" % name,
        "%s() {" % fn,
        '  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]}',
        '  local cmd="" i',
    ]
    if commands:
        lines += [
            "  for ((i = 1; i < COMP_CWORD; i++)); do",
            "    case ${COMP_WORDS[i]} in",
            "      %s) cmd=${COMP_WORDS[i]}; break ;;" % "|".join(commands),
            "    esac",
            "  done",
        ]
    if value_cases:
        lines.append("  case $prev in")
        for n, action in value_cases.items():
            lines.append("    %s) %s; return ;;" % (n, action))
        lines.append("  esac")
    lines.append('  local opts="%s"' % words(global_options))
    if commands:
        lines.append("  case $cmd in")
        for command, (opts, _) in commands.items():
            lines.append('    %s) opts+=" %s" ;;' % (command, words(opts)))
        lines.append("  esac")
    lines += [
        "  if [[ $cur == -* ]]; then",
        '    COMPREPLY=($(compgen -W "$opts" -- "$cur"))',
    ]
    if commands:
        lines += [
            "  elif [[ -z $cmd ]]; then",
            '    COMPREPLY=($(compgen -W "%s" -- "$cur"))' % " ".join(commands),
        ]
    lines += [
        "  else",
        '    COMPREPLY=($(compgen -f -- "$cur"))',
        "  fi",
        "}",
        "complete -o filenames -F %s %s" % (fn, name),
    ]
    return "\n".join(lines) + "\n"


def zsh_quote(text):
    return "'" + text.replace("'", "'\\''") + "'"


def zsh_description(text):
    # _arguments ends a description at "]"; ":" starts the value's part.
    return text.replace("[", "(").replace("]", ")").replace(":", " ")


def zsh_specs(options):
    specs = []
    for o in options:
        for n in o.names:
            spec = n + ("=" if o.value_type and n.startswith("--") else "")
            spec += "[%s]" % zsh_description(o.help)
            if o.choices:
                spec += ":value:(%s)" % " ".join(o.choices)
            elif o.completes_paths():
                spec += ":file:_files"
            elif o.value_type:
                spec += ":value: "
            specs.append(zsh_quote(spec))
    return specs


def zsh_script(name, global_options, commands):
    fn = "_mg_" + name.replace("-", "_")
    indent = "\n    "
    lines = [
        "#compdef %s" % name,
        "# zsh completion for %s, generated from its --help by "
        "cmake/completions.py" % name,
        "%s() {" % fn,
        "  local -a global=(%s%s)" % (indent, indent.join(zsh_specs(global_options))),
    ]
    if not commands:
        lines += ["  _arguments $global '*:file:_files'", "}"]
    else:
        described = [zsh_quote("%s:%s" % (c, zsh_description(d)))
                     for c, (_, d) in commands.items()]
        lines += [
            "  local -a commands=(%s%s)" % (indent, indent.join(described)),
            "  local state",
            "  _arguments -C $global '1:command:->command' '*::argument:->argument'",
            "  case $state in",
            "    command) _describe -t commands command commands ;;",
            "    argument)",
            "      case $words[1] in",
        ]
        for command, (opts, _) in commands.items():
            specs = " ".join(zsh_specs(opts))
            lines.append("        %s) _arguments $global %s '*:file:_files' ;;"
                         % (command, specs))
        lines += ["      esac ;;", "  esac", "}"]
    lines.append('%s "$@"' % fn)
    return "\n".join(lines) + "\n"


def main():
    name, binary, bash_out, zsh_out = sys.argv[1:]
    global_options, subcommands = parse_help(run_help(binary))
    commands = {}
    for command, description in subcommands.items():
        opts, _ = parse_help(run_help(binary, command))
        known = {n for o in global_options for n in o.names}
        commands[command] = (
            [o for o in opts if not known.intersection(o.names)], description)
    if not global_options:
        sys.exit("completions.py: no options in %s --help" % binary)
    for path in (bash_out, zsh_out):
        os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(bash_out, "w") as f:
        f.write(bash_script(name, global_options, commands))
    with open(zsh_out, "w") as f:
        f.write(zsh_script(name, global_options, commands))


if __name__ == "__main__":
    main()
