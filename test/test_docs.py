"""The documentation: short README, pages that exist, tables that are current and complete."""

import re

import pytest

from cdpr_fk_ros import benchmarks, doc_tables
from cdpr_fk_ros.methods import SETTINGS
from cdpr_fk_ros.robot import NOISE_KEYS, ROBOT_KEYS
from cdpr_fk_ros.ros import contract

from conftest import ROOT

DOCS = ROOT / 'docs'
PAGES = ('nodes.md', 'robot.md', 'method.md', 'tools.md', 'benchmarks.md')


def docs_text():
    return '\n'.join(path.read_text(encoding='utf-8') for path in sorted(DOCS.glob('*.md')))


def test_the_readme_is_at_most_250_lines_and_every_docs_page_exists():
    assert len((ROOT / 'README.md').read_text(encoding='utf-8').splitlines()) <= 250
    for page in PAGES:
        assert (DOCS / page).is_file(), page
    assert (ROOT / 'CHANGELOG.rst').is_file()


def test_the_generated_tables_in_docs_are_current():
    for page in {page for page, _ in doc_tables.BLOCKS.values()}:
        text = (DOCS / page).read_text(encoding='utf-8')
        assert doc_tables.render(text, page) == text, \
            f'docs/{page}: regenerate with python -m cdpr_fk_ros.doc_tables'


def test_a_page_without_the_markers_of_its_block_is_refused_by_name():
    with pytest.raises(ValueError, match="docs/robot.md lacks the markers of the generated "
                                         "block 'robot-keys'"):
        doc_tables.render('# no markers\n', 'robot.md')


#: Every node parameter table of the contract (a table added there is found too), the
#: robot file's keys and the solver settings.
PARAMETER_TABLES = {
    **{name: table for name, table in vars(contract).items()
       if isinstance(table, dict) and table
       and all(isinstance(p, contract.Param) for p in table.values())},
    'ROBOT_KEYS': ROBOT_KEYS, 'NOISE_KEYS': NOISE_KEYS, 'SETTINGS': SETTINGS}


def test_the_contract_s_parameter_tables_are_all_found():
    assert {'ESTIMATOR_PARAMETERS', 'COMPARISON_PARAMETERS',
            'SIMULATOR_PARAMETERS'} <= set(PARAMETER_TABLES)


@pytest.mark.parametrize('name', sorted(PARAMETER_TABLES))
def test_every_parameter_of_the_contract_tables_appears_in_docs(name):
    text = docs_text()
    missing = [key for key in PARAMETER_TABLES[name] if f'`{key}`' not in text]
    assert not missing, f'{name}: not in docs/: {missing}'


def test_every_topic_and_message_field_of_the_contract_appears_in_the_nodes_page():
    text = (DOCS / 'nodes.md').read_text(encoding='utf-8')
    topics = [value for name, value in vars(contract).items()
              if name.isupper() and isinstance(value, str)]
    assert 'joint_states' in topics and '~/reset' in topics
    missing = [t for t in topics if f'`{t}' not in text]
    missing += [f for f in contract.SOLVE_INFO_FIELDS if f'`{f}`' not in text]
    methods = '`, `'.join(contract.PREFIXES)
    assert f'(`{methods}`)' in text
    missing += [f for f in contract.COMPARISON_FIELDS
                if f'`<method>_{f.split("_", 1)[1]}`' not in text]
    assert not missing, f'not in docs/nodes.md: {missing}'


def test_every_relative_link_of_the_readme_and_the_docs_leads_to_a_file():
    for path in [ROOT / 'README.md', *DOCS.glob('*.md')]:
        for target in re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', path.read_text('utf-8')):
            if '://' not in target:
                assert (path.parent / target).exists(), (path.name, target)


def test_every_anchor_of_a_docs_link_is_a_heading_of_its_page():
    def anchors(path):
        headings = re.findall(r'^#+ (.+)$', path.read_text(encoding='utf-8'), re.M)
        return {re.sub(r'[^\w\- ]', '', h.lower()).replace(' ', '-') for h in headings}

    for path in [ROOT / 'README.md', *DOCS.glob('*.md')]:
        for target, anchor in re.findall(r'\]\(([^)#\s]*)#([^)\s]+)\)',
                                         path.read_text(encoding='utf-8')):
            page = (path.parent / target) if target else path
            assert anchor in anchors(page), (path.name, target, anchor)


def test_the_benchmarks_file_is_the_script_s_with_one_section_per_benchmark():
    text = (DOCS / 'benchmarks.md').read_text(encoding='utf-8')
    assert text.startswith(benchmarks.HEADER)
    sections = benchmarks.existing_sections(text)
    assert list(sections) == list(benchmarks.BENCHMARKS)
    assert benchmarks.assemble(sections) == text
    for name, section in sections.items():
        assert section.count('## ') == 1, name
        assert '- Command: `python -m cdpr_fk_ros.benchmarks' in section, name
        assert '- Date: ' in section and 'commit: ' in section, name


def test_the_benchmarks_script_writes_its_sections_and_keeps_the_others(tmp_path):
    out = tmp_path / 'benchmarks.md'
    kept = '\n'.join([benchmarks._marker('load'), '## Load', '', 'kept as it was',
                      benchmarks._marker('load', end=True)])
    out.write_text(benchmarks.assemble({'load': kept}))
    assert benchmarks.main(['--only', 'speed', 'sag', '--repeats', '2',
                            '--speed-waypoints', '12', '--sag-waypoints', '12',
                            '--out', str(out)]) == 0
    sections = benchmarks.existing_sections(out.read_text())
    assert sections['load'] == kept
    # One block per robot (the paper's and random:105 by default): robot, method, ...
    robot = None
    rows = {}
    for line in sections['speed'].splitlines():
        cells = [cell.strip() for cell in line.split('|')[1:-1]]
        if len(cells) == 8 and cells[1] in ('lm (baseline)', 'ufknn'):
            robot = cells[0] or robot
            rows[robot, cells[1]] = cells
    assert set(rows) == {(robot, method) for robot in ('paper_robot.yaml', 'random:105')
                         for method in ('lm (baseline)', 'ufknn')}
    for robot in ('paper_robot.yaml', 'random:105'):
        assert rows[robot, 'lm (baseline)'][5] == '1'       # the baseline against itself
        assert rows[robot, 'ufknn'][2] == '12/12'           # every waypoint converged
        assert float(rows[robot, 'ufknn'][6]) < 1e-6        # position error, m
    sag = [line for line in sections['sag'].splitlines() if line.startswith(('| ufknn',
                                                                            '| lm'))]
    assert len(sag) == 2
    assert '--speed-waypoints 12' in sections['speed']


def test_the_load_thresholds_compare_fk_node_with_the_echo_of_the_same_run():
    echo = {'share': 0.9990, 'p50': 0.5e-3, 'p99': 1.0e-3, 'cpu_per_message': 0.2e-3}
    good = {'share': 0.9981, 'p50': 1.0e-3, 'p99': 5.0e-3, 'cpu_per_message': 0.5e-3}
    assert all(test(good, echo) for _, test in benchmarks.LOAD_THRESHOLDS.values())
    for key, worse in (('share', 0.9979), ('p50', 1.01e-3), ('p99', 5.01e-3),
                       ('cpu_per_message', 0.51e-3)):
        failing = [name for name, (_, test) in benchmarks.LOAD_THRESHOLDS.items()
                   if not test(dict(good, **{key: worse}), echo)]
        assert failing == [key]
    slow_echo = dict(echo, p99=4e-3)
    assert benchmarks.LOAD_THRESHOLDS['p99'][1](dict(good, p99=11.9e-3), slow_echo)
    assert not benchmarks.LOAD_THRESHOLDS['p99'][1](dict(good, p99=12.1e-3), slow_echo)
