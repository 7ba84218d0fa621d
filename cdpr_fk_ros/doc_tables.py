"""The docs' parameter tables, generated from the tables the code reads.

    python -m cdpr_fk_ros.doc_tables            # rewrite the generated blocks in docs/
    python -m cdpr_fk_ros.doc_tables --check    # exit 1 if one is not current

A generated block in a ``docs/*.md`` page sits between two markers, and only the text
between them is rewritten::

    <!-- generated: robot-keys (python -m cdpr_fk_ros.doc_tables) -->
    ...
    <!-- end generated: robot-keys -->

The prose around the blocks is written by hand. :data:`BLOCKS` says which table each
block shows: the node parameters of :mod:`cdpr_fk_ros.ros.contract`, the robot file's
keys (``ROBOT_KEYS``, ``NOISE_KEYS`` of :mod:`cdpr_fk_ros.robot`, ``SENSOR_KEYS`` of
:mod:`cdpr_fk_ros.sensors`) and the solver settings
(``SETTINGS`` of :mod:`cdpr_fk_ros.methods`). A new table is one entry there and one pair
of markers in a page; ``test/test_docs.py`` checks that every block is current.
"""

import argparse
import pathlib
import re
import sys

from .methods import SETTINGS
from .robot import NOISE_KEYS, ROBOT_KEYS
from .sensors import SENSOR_KEYS
from .ros import contract

DOCS = pathlib.Path(__file__).resolve().parents[1] / 'docs'


def _cell(text):
    return str(text).replace('|', '\\|')


def _value(value):
    """A default as it is written in a parameters file."""
    if value == '':
        return '`""`'
    if isinstance(value, bool):
        return f'`{str(value).lower()}`'
    return f'`{value!r}`'.replace("'", '"')


def parameter_table(table):
    """Markdown table of a contract parameter table (name -> ``contract.Param``)."""
    lines = ['| parameter | default | meaning, unit | range | at run time |',
             '|---|---|---|---|---|']
    for name, param in table.items():
        if param.choices:
            limits = 'one of ' + ', '.join(f'`{c}`' for c in param.choices)
        elif param.low is not None:
            limits = f'{param.low:g} to {param.high:g}'
        else:
            limits = ''
        lines.append(f'| `{name}` | {_value(param.default)} | {_cell(param.description)} '
                     f'| {limits} | {"read-only" if param.read_only else "settable"} |')
    return lines


def robot_keys_table():
    """Markdown table of ``ROBOT_KEYS``."""
    lines = ['| key | required | meaning, unit, default |', '|---|---|---|']
    for key, (required, description, *_) in ROBOT_KEYS.items():
        lines.append(f'| `{key}` | {"yes" if required else "no"} | {_cell(description)} |')
    return lines


def keys_table(table):
    """Markdown table of a key -> (default, description) table (``NOISE_KEYS``,
    ``SENSOR_KEYS``)."""
    lines = ['| key | default | meaning, unit |', '|---|---|---|']
    for key, (default, description, *_) in table.items():
        lines.append(f'| `{key}` | {_value(default)} | {_cell(description)} |')
    return lines


def settings_table():
    """Markdown table of the solver ``SETTINGS``."""
    lines = ['| setting | default | type | meaning, unit |', '|---|---|---|---|']
    for key, (default, kind, description, *_) in SETTINGS.items():
        lines.append(f'| `{key}` | {_value(default)} | {kind.__name__} '
                     f'| {_cell(description)} |')
    return lines


#: Generated blocks: name -> (page under docs/, function returning its lines).
BLOCKS = {
    'estimator-parameters': ('nodes.md',
                             lambda: parameter_table(contract.ESTIMATOR_PARAMETERS)),
    'comparison-parameters': ('nodes.md',
                              lambda: parameter_table(contract.COMPARISON_PARAMETERS)),
    'simulator-parameters': ('nodes.md',
                             lambda: parameter_table(contract.SIMULATOR_PARAMETERS)),
    'robot-keys': ('robot.md', robot_keys_table),
    'noise-keys': ('robot.md', lambda: keys_table(NOISE_KEYS)),
    'sensor-keys': ('robot.md', lambda: keys_table(SENSOR_KEYS)),
    'solver-settings': ('robot.md', settings_table),
}


def _pattern(name):
    return re.compile(r'(<!-- generated: ' + re.escape(name) + r' [^\n]*-->\n)(.*?)'
                      r'(<!-- end generated: ' + re.escape(name) + r' -->)', re.S)


def render(text, page):
    """``text`` of ``page`` with each of its generated blocks rewritten.

    Raises
    ------
    ValueError
        Naming the block, when a block of this page has no markers in ``text``.
    """
    for name, (block_page, lines) in BLOCKS.items():
        if block_page != page:
            continue
        pattern = _pattern(name)
        if not pattern.search(text):
            raise ValueError(f'docs/{page} lacks the markers of the generated block {name!r}')
        body = '\n'.join(lines()) + '\n'
        text = pattern.sub(lambda match: match.group(1) + body + match.group(3), text)
    return text


def main(argv=None):
    """Command line; see the module docstring."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.doc_tables',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--check', action='store_true',
                        help='change nothing; exit 1 if a block is not current')
    parser.add_argument('--docs', default=str(DOCS), help='the docs directory')
    args = parser.parse_args(argv)
    stale = []
    for page in sorted({page for page, _ in BLOCKS.values()}):
        path = pathlib.Path(args.docs) / page
        text = path.read_text(encoding='utf-8')
        try:
            new = render(text, page)
        except ValueError as error:
            print(f'error: {error}', file=sys.stderr)
            return 2
        if new != text:
            stale.append(page)
            if not args.check:
                path.write_text(new, encoding='utf-8')
    if stale:
        print(('not current: ' if args.check else 'rewritten: ') + ', '.join(stale))
    return 1 if stale and args.check else 0


if __name__ == '__main__':
    sys.exit(main())
