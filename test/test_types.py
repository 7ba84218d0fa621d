"""Type hints on the public API, checked by mypy (issue 18): the package passes, and the
annotated modules stay strict, so that the check cannot be weakened unseen in setup.cfg."""

import configparser
import subprocess
import sys
import time

from conftest import ROOT

PACKAGE = ROOT / 'cdpr_fk_ros'
#: The core's modules annotated throughout (public and private functions, class attributes).
STRICT_CORE = ('admissibility', 'branches', 'cable_models', 'catenary', 'columns', 'csvio',
               'dynamics', 'equilibrium', 'fusion', 'kinematics', 'learned', 'motion',
               'pathfile', 'pulley', 'residual', 'robot', 'rotation', 'sensors', 'trajectory',
               'typing_', 'uncertainty', 'workspace')


def strict_modules():
    """Every module that setup.cfg must hold to ``disallow_untyped_defs``: the core's of
    :data:`STRICT_CORE` and every module of ``ros/``, the new ones too."""
    ros = {'cdpr_fk_ros.ros' + ('' if path.stem == '__init__' else '.' + path.stem)
           for path in (PACKAGE / 'ros').glob('*.py')}
    return {f'cdpr_fk_ros.{name}' for name in STRICT_CORE} | ros


def mypy_sections(path=ROOT / 'setup.cfg'):
    """(global ``[mypy]`` section, {module pattern: [its sections]}) of a config file."""
    config = configparser.ConfigParser()
    config.read(path, encoding='utf-8')
    patterns = {}
    for name in config.sections():
        if name.startswith('mypy-'):
            for pattern in name[len('mypy-'):].split(','):
                patterns.setdefault(pattern.strip(), []).append(config[name])
    return config['mypy'], patterns


def weakened(module, patterns):
    """Why ``module`` is not strict under ``patterns`` (:func:`mypy_sections`), or ''."""
    sections = patterns.get(module)
    if not sections:
        return f'{module}: no [mypy-{module}] section'
    values = [section.getboolean('disallow_untyped_defs') for section in sections
              if 'disallow_untyped_defs' in section]
    if not values or not all(values):
        return f'{module}: not disallow_untyped_defs = True'
    for section in sections:
        for option in ('ignore_errors', 'allow_untyped_defs', 'allow_incomplete_defs'):
            if section.getboolean(option, fallback=False):
                return f'{module}: {option} = True'
        if section.get('disable_error_code', '').strip():
            return f'{module}: disable_error_code = {section["disable_error_code"]}'
    return ''


def test_the_annotated_modules_stay_strict():
    settings, patterns = mypy_sections()
    assert settings.get('python_version') == '3.11'
    assert not settings.getboolean('ignore_errors', fallback=False)
    assert settings.get('follow_imports', 'normal') == 'normal'
    modules = strict_modules()
    assert len(modules) > 20 and 'cdpr_fk_ros.ros.estimator_node' in modules
    problems = sorted(filter(None, (weakened(module, patterns) for module in modules)))
    assert not problems, '\n'.join(problems)
    # A wildcard must not switch the package off either (exact names win over wildcards,
    # but a wildcard's ignore_errors would reach a module added later).
    for pattern, sections in patterns.items():
        if pattern.startswith('cdpr_fk_ros') and '*' in pattern:
            assert not any(s.getboolean('ignore_errors', fallback=False) for s in sections), \
                pattern


def test_the_strictness_check_sees_a_weakened_config(tmp_path):
    config = tmp_path / 'setup.cfg'
    config.write_text('[mypy]\npython_version = 3.11\n'
                      '[mypy-cdpr_fk_ros.robot,cdpr_fk_ros.sensors]\n'
                      'disallow_untyped_defs = True\n'
                      '[mypy-cdpr_fk_ros.sensors]\nignore_errors = True\n'
                      '[mypy-cdpr_fk_ros.motion]\ndisallow_untyped_defs = False\n'
                      '[mypy-cdpr_fk_ros.columns]\ndisallow_untyped_defs = True\n'
                      'disable_error_code = arg-type\n')
    _, patterns = mypy_sections(config)
    assert weakened('cdpr_fk_ros.robot', patterns) == ''
    assert 'ignore_errors' in weakened('cdpr_fk_ros.sensors', patterns)
    assert 'disallow_untyped_defs' in weakened('cdpr_fk_ros.motion', patterns)
    assert 'disable_error_code' in weakened('cdpr_fk_ros.columns', patterns)
    assert 'no [mypy-cdpr_fk_ros.learned] section' in weakened('cdpr_fk_ros.learned', patterns)


def test_mypy_passes_on_the_package(tmp_path):
    # From the project root, so that setup.cfg is the configuration; a fresh cache each run.
    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, '-m', 'mypy', '--cache-dir', str(tmp_path / 'mypy_cache'),
         'cdpr_fk_ros'], cwd=ROOT, capture_output=True, text=True, timeout=600)
    print(f'mypy cdpr_fk_ros: {time.monotonic() - start:.1f} s')
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'Success: no issues found' in done.stdout, done.stdout
