"""The study config: the repository's sbmpd.toml (every method parameter with its default), with
an optional `--config FILE` merged over it. A FILE may hold only the keys it changes; a section
or key that sbmpd.toml does not have, or a value of another type, is an error naming the file.
Command-line flags override both (each entry point takes its defaults from `load()`)."""

import argparse
import copy
import os
import sys
import tomllib

from . import REPO

DEFAULT_FILE = os.path.join(REPO, "sbmpd.toml")


class ConfigError(ValueError):
    """A config file that cannot be read or does not fit sbmpd.toml; the message names the file."""


def read_toml(path):
    """The TOML file at `path` as a dict; ConfigError naming the file on a read or syntax error."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except OSError as e:
        raise ConfigError("%s: cannot read: %s" % (path, e.strerror)) from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("%s: not valid TOML: %s" % (path, e)) from None


def merged(base, over, path):
    """`base` with the sections and keys of `over` replacing its values (types must agree; an int
    may stand for a float)."""
    out = copy.deepcopy(base)
    for section, values in over.items():
        if section not in base or not isinstance(values, dict):
            raise ConfigError("%s: unknown section [%s]" % (path, section))
        for key, value in values.items():
            if key not in base[section]:
                raise ConfigError("%s: unknown key %s in [%s]" % (path, key, section))
            want = type(base[section][key])
            ok = isinstance(value, want) and not (want is int and isinstance(value, bool))
            if want is float and isinstance(value, int) and not isinstance(value, bool):
                value, ok = float(value), True
            if not ok:
                raise ConfigError("%s: [%s] %s must be a %s, not %r" % (path, section, key, want.__name__, value))
            out[section][key] = value
    return out


def load(path=None):
    """sbmpd.toml, with the file at `path` (if any) merged over it."""
    cfg = read_toml(DEFAULT_FILE)
    if path:
        cfg = merged(cfg, read_toml(path), path)
    return cfg


def from_argv(argv, prog):
    """The config an entry point's command line asks for (`--config FILE` or `--config=FILE`,
    looked for before the full parse so that it can set the parser's defaults). Exits 2 with one
    line naming the file when it is bad."""
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--config")
    known, _ = pre.parse_known_args(argv)
    try:
        return load(known.config)
    except ConfigError as e:
        print("%s: error: %s" % (prog, e), file=sys.stderr)
        raise SystemExit(2) from None


def add_argument(ap):
    """The `--config FILE` option of every entry point."""
    ap.add_argument("--config", metavar="FILE",
                    help="study config merged over the repository's sbmpd.toml (only the keys it changes); "
                         "flags override it")
