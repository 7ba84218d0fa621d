"""The bench and path command lines, end to end, as a user runs them."""

import subprocess
import sys

import numpy as np

from cdpr_fk_ros.csvio import read_results_csv

from conftest import PAPER_YAML, ROOT, random_robot_parameters, write_robot_yaml


def run(*args):
    return subprocess.run([sys.executable, '-m', *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def test_path_then_bench_reproduces_ground_truth_for_each_method(tmp_path):
    path_csv = tmp_path / 'path.csv'
    done = run('cdpr_fk_ros.path', '--params', str(PAPER_YAML), '--out', str(path_csv),
               '--waypoints', '30')
    assert done.returncode == 0, done.stderr
    truth = read_results_csv(path_csv)
    for method in ('lm', 'ufknn'):
        out = tmp_path / f'{method}.csv'
        done = run('cdpr_fk_ros.bench', '--params', str(PAPER_YAML), '--path', str(path_csv),
                   '--method', method, '--out', str(out))
        assert done.returncode == 0, done.stderr
        assert '30/30 rows converged' in done.stdout
        result = read_results_csv(out)
        columns = list(result)
        assert columns[-8:] == ['swivel_1', 'swivel_2', 'swivel_3', 'swivel_4', 'chi2',
                                'chi2_dof', 'chi2_p', 'suspect']
        assert np.isnan(result['swivel_1']).all()            # the paper robot has no pulleys
        # No sensor columns: a square problem, no chi^2 (NaN, 0 dof, no suspect).
        assert np.isnan(result['chi2']).all() and (result['chi2_dof'] == 0).all()
        assert (result['suspect'] == '').all()
        start = columns.index('solve_time_s')
        assert columns[start:start + 30] == [
            'solve_time_s', 'iterations', 'loss', 'converged', 'slack', 'stability_margin',
            'solutions', 'solutions_complete', 'energy_gap', 'branch_excess', 'sd_x', 'sd_y',
            'sd_z', 'sd_roll', 'sd_pitch', 'sd_yaw', 'sd_t_1',
            'sd_t_2', 'sd_t_3', 'sd_t_4', 'p_x', 'p_y', 'p_z', 'p_roll', 'p_pitch', 'p_yaw',
            'p_t_1', 'p_t_2', 'p_t_3', 'p_t_4']
        # The network's own output is there for ufknn only.
        assert np.isfinite(result['p_x']).all() == method.startswith('ufknn')
        # The paper's file declares no noise: the defaults, 10 um on the lengths.
        assert np.all(result['sd_x'] > 0) and np.all(result['sd_x'] < 1e-3)
        assert np.all(result['converged'] == 1)
        assert np.all(result['slack'] == '') and np.all(result['stability_margin'] > 0)
        assert np.all(result['solutions'] == 1)
        for key in ('x', 'y', 'z'):
            assert np.abs(result[key] - truth[key]).max() < 1e-6
        for key in ('roll', 'pitch', 'yaw'):
            assert np.abs(result[key] - truth[key]).max() < 1e-6
        for i in range(1, 5):
            assert np.abs(result[f't_{i}'] - truth[f't_{i}']).max() < 1e-4
        assert np.all(result['solve_time_s'] > 0)


def test_bad_rows_are_flagged_and_the_run_goes_on(tmp_path):
    params, height = random_robot_parameters(5, 21)
    robot_yaml = write_robot_yaml(tmp_path / 'robot.yaml', params)
    path_csv = tmp_path / 'path.csv'
    done = run('cdpr_fk_ros.path', '--params', str(robot_yaml), '--out', str(path_csv),
               '--waypoints', '8', '--radius', '0.2', '--z-start', str(height - 1.5),
               '--z-end', str(height - 1.2), '--tensions', '10', '12', '9', '11', '10')
    assert done.returncode == 0, done.stderr
    lines = path_csv.read_text().splitlines()
    fields = lines[3].split(',')
    fields[0] = 'nan'
    lines[3] = ','.join(fields)                       # row 3: NaN length
    fields = lines[5].split(',')
    fields[1] = '-1.0'
    lines[5] = ','.join(fields)                       # row 5: negative length
    lines[6] = ','.join(lines[6].split(',')[:4])      # row 6: wrong field count
    path_csv.write_text('\n'.join(lines) + '\n')
    out = tmp_path / 'out.csv'
    done = run('cdpr_fk_ros.bench', '--params', str(robot_yaml), '--path', str(path_csv),
               '--method', 'ufknn', '--out', str(out))
    assert done.returncode == 0, done.stderr
    for row in (3, 5, 6):
        assert f'row {row}: not solved' in done.stderr
    result = read_results_csv(out)
    assert len(result['x']) == 8
    assert result['converged'].tolist() == [1, 1, 0, 1, 0, 0, 1, 1]
    assert np.all(np.isnan(result['x'][[2, 4, 5]]))
    good = result['converged'] == 1
    assert np.all(np.isfinite(result['x'][good]))


def test_malformed_files_exit_2_naming_what_is_missing(tmp_path):
    bad = tmp_path / 'bad.csv'
    bad.write_text('l_1,l_2,l_3,fx,fy,fz,tx,ty,tz\n1,2,3,0,0,-50,0,0,0\n')
    done = run('cdpr_fk_ros.bench', '--params', str(PAPER_YAML), '--path', str(bad),
               '--method', 'lm', '--out', str(tmp_path / 'o.csv'))
    assert done.returncode == 2
    assert 'lacks required column(s) l_4' in done.stderr
    done = run('cdpr_fk_ros.bench', '--params', str(PAPER_YAML),
               '--path', str(tmp_path / 'nope.csv'), '--method', 'lm',
               '--out', str(tmp_path / 'o.csv'))
    assert done.returncode == 2 and 'cannot read' in done.stderr
    robot_yaml = tmp_path / 'r.yaml'
    robot_yaml.write_text(PAPER_YAML.read_text().replace('robot.platform_mass: 5.6',
                                                         'robot.platform_mass: -5.6'))
    done = run('cdpr_fk_ros.bench', '--params', str(robot_yaml), '--path', str(bad),
               '--method', 'lm', '--out', str(tmp_path / 'o.csv'))
    assert done.returncode == 2
    assert 'robot.platform_mass must be finite and > 0, got -5.6' in done.stderr


def test_bench_on_a_sagging_robot_writes_both_tensions(tmp_path):
    params, height = random_robot_parameters(4, 31)
    params.update({'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': 0.3})
    robot_yaml = write_robot_yaml(tmp_path / 'robot.yaml', params)
    path_csv = tmp_path / 'path.csv'
    done = run('cdpr_fk_ros.path', '--params', str(robot_yaml), '--out', str(path_csv),
               '--waypoints', '6', '--radius', '0.2', '--z-start', str(height - 1.5),
               '--z-end', str(height - 1.2))
    assert done.returncode == 0, done.stderr
    truth = read_results_csv(path_csv)
    for method in ('lm', 'ufknn'):
        out = tmp_path / f'{method}.csv'
        done = run('cdpr_fk_ros.bench', '--params', str(robot_yaml), '--path', str(path_csv),
                   '--method', method, '--out', str(out), '--cold')
        assert done.returncode == 0, done.stderr
        assert 'rows converged to the truth (1e-6 m, 1e-6 rad, 1e-4 N at both ends): 6/6' \
            in done.stdout
        result = read_results_csv(out)
        for i in range(1, 5):
            assert np.all(result[f'te_{i}'] - result[f't_{i}'] > 0.1)
            assert np.abs(result[f'te_{i}'] - truth[f'te_{i}']).max() < 1e-4
    done = run('cdpr_fk_ros.bench', '--params', str(robot_yaml), '--path', str(path_csv),
               '--method', 'ufknn_paper', '--out', str(tmp_path / 'p.csv'))
    assert done.returncode == 2 and 'ufknn_paper solves the straight elastic model' in \
        done.stderr
