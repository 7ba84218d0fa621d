"""The layout: a ROS-free core, the solvers, the tools, and ``ros/``, which imports the core
and the solvers only, never the tools (issue 18, section 4)."""

import ast
import importlib
import re


from conftest import ROOT

PACKAGE = ROOT / 'cdpr_fk_ros'
#: The ROS-free core: the robot, its models, the statics, the uncertainty and the sensors,
#: the reference paths and the CSV column names that the nodes use too, and the type aliases.
CORE = {'__init__', 'admissibility', 'branches', 'cable_models', 'catenary', 'catenary_pulley',
        'columns',
        'dynamics', 'equilibrium', 'fusion', 'kinematics', 'learned', 'motion', 'pathfile',
        'pulley', 'residual', 'robot', 'rotation', 'sensors', 'trajectory', 'typing_',
        'uncertainty', 'workspace'}
SOLVERS = {'estimator', 'lm', 'methods', 'ufknn'}
#: Command-line programs and what only they use: ``ros/`` never imports these.
TOOLS = {'bench', 'benchmarks', 'calibrate', 'calibrate_bench', 'csvio', 'demo',
         'doc_tables', 'figures', 'fusion_bench', 'lm_comparison', 'load_bench',
         'loop_bench', 'path', 'report', 'sag_bench', 'train'}


def imported_modules(path, root=PACKAGE):
    """(line, cdpr_fk_ros module imported, as dotted name) of every import in ``path``, a
    file under ``root`` (the package's directory), relative imports resolved."""
    package = ['cdpr_fk_ros'] + list(path.relative_to(root).parts[:-1])
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = '.'.join(base + ([node.module] if node.module else []))
            out.append((node.lineno, module))
            # ``from .. import path``: the names may be modules themselves.
            out += [(node.lineno, f'{module}.{alias.name}') for alias in node.names]
    return [(line, name) for line, name in out
            if name == 'cdpr_fk_ros' or name.startswith('cdpr_fk_ros.')]


def test_every_module_of_the_package_is_core_solver_or_tool():
    modules = {path.stem for path in PACKAGE.glob('*.py')}
    unplaced = sorted(modules - CORE - SOLVERS - TOOLS)
    assert not unplaced, f'place {unplaced} in CORE, SOLVERS or TOOLS of {__file__}'
    assert not CORE & SOLVERS and not CORE & TOOLS and not SOLVERS & TOOLS


def test_ros_imports_the_core_and_the_solvers_only_never_a_tool():
    modules = sorted((PACKAGE / 'ros').rglob('*.py'))
    assert len(modules) > 10
    offences = tool_imports(modules)
    assert not offences, '\n'.join(offences)


def tool_imports(paths):
    """'file:line imports the tool cdpr_fk_ros.X' for each import of a tool in ``paths``."""
    offences = set()
    for path in paths:
        for line, name in imported_modules(path):
            parts = name.split('.')
            if len(parts) > 1 and parts[1] in TOOLS:
                offences.add(f'{path.relative_to(ROOT)}:{line} imports the tool '
                             f'cdpr_fk_ros.{parts[1]}')
    return sorted(offences)


def test_the_core_and_the_solvers_import_no_tool():
    offences = tool_imports(PACKAGE / f'{name}.py' for name in sorted(CORE | SOLVERS)
                            if (PACKAGE / f'{name}.py').exists())
    assert not offences, '\n'.join(offences)


def test_the_import_check_sees_relative_and_absolute_imports(tmp_path):
    # A module under ros/ that imports tools in each way the check must catch.
    ros = tmp_path / 'cdpr_fk_ros' / 'ros'
    ros.mkdir(parents=True)
    module = ros / 'offender.py'
    module.write_text('from ..path import spiral\nfrom .. import report\n'
                      'import cdpr_fk_ros.csvio\nfrom cdpr_fk_ros.bench import run_path\n'
                      'from ..robot import Robot\nfrom . import contract\n')
    names = [name for _, name in imported_modules(module, tmp_path / 'cdpr_fk_ros')]
    tools = {name.split('.')[1] for name in names if len(name.split('.')) > 1
             and name.split('.')[1] in TOOLS}
    assert tools == {'path', 'report', 'csvio', 'bench'}
    assert 'cdpr_fk_ros.robot' in names and 'cdpr_fk_ros.ros.contract' in names


def test_every_console_script_names_a_function_that_exists():
    # The programs moved out of ros/ (demo, lm_comparison): setup.py must follow them.
    scripts = re.findall(r"'(\w+) = ([\w.]+):(\w+)'", (ROOT / 'setup.py').read_text())
    assert {name for name, _, _ in scripts} >= {'fk_node', 'lm_node', 'winch_sim', 'demo',
                                                'comparison', 'lm_comparison', 'load_bench'}
    for name, module, function in scripts:
        assert callable(getattr(importlib.import_module(module), function, None)), name
