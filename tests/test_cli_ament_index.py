"""ament_index_python over AMENT_PREFIX_PATH: prefixes, share directories, package lists."""
import os

import pytest
from ament_index_python.packages import (
    PackageNotFoundError, get_package_prefix, get_package_share_directory,
    get_package_share_path, get_packages_with_prefixes)
from ament_index_python.resources import get_resource, has_resource
from ament_index_python.search_paths import get_search_paths

from test_cli_support import make_fake_package


@pytest.fixture
def two_prefixes(tmp_path, monkeypatch):
    first = make_fake_package(tmp_path / 'first', 'pkg_a')
    make_fake_package(first, 'shared_pkg')
    second = make_fake_package(tmp_path / 'second', 'pkg_b')
    make_fake_package(second, 'shared_pkg')
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join(
        [str(first), str(tmp_path / 'missing'), str(second)]))
    return first, second


def test_prefix_and_share_directory_of_a_package(two_prefixes):
    first, second = two_prefixes
    assert get_package_prefix('pkg_b') == str(second)
    assert get_package_share_directory('pkg_b') == str(second / 'share' / 'pkg_b')
    assert get_package_share_path('pkg_a') == first / 'share' / 'pkg_a'


def test_the_first_prefix_wins_and_missing_prefixes_are_skipped(two_prefixes):
    first, second = two_prefixes
    assert get_package_prefix('shared_pkg') == str(first)
    assert get_search_paths() == [str(first), str(second)]
    assert get_packages_with_prefixes() == {
        'pkg_a': str(first), 'shared_pkg': str(first), 'pkg_b': str(second)}


def test_unknown_package_raises_package_not_found_error_a_key_error(two_prefixes):
    with pytest.raises(PackageNotFoundError, match="package 'nope' not found"):
        get_package_prefix('nope')
    with pytest.raises(KeyError):
        get_package_share_directory('nope')


def test_resources_are_files_of_the_resource_index(two_prefixes):
    first, _ = two_prefixes
    assert get_resource('packages', 'pkg_a') == ('', str(first))
    assert has_resource('packages', 'pkg_a') == str(first)   # the prefix that has it
    assert has_resource('packages', 'nope') is False


def test_unset_ament_prefix_path_is_an_environment_error(monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    with pytest.raises(EnvironmentError):
        get_package_prefix('rlp_sim_pkg')


def test_the_built_workspace_is_found_after_sourcing_setup_bash():
    # `source ros2_ws/install/setup.bash` (done by the test command) puts the packages on the path.
    share = get_package_share_directory('rlp_sim_pkg')
    assert os.path.isfile(os.path.join(share, 'package.xml'))
    packages = get_packages_with_prefixes()
    for name in ('rlp_description', 'rlp_sim_pkg', 'rlp_perception_pkg', 'rlp_policy_pkg', 'rlp_driver_pkg'):
        assert name in packages
    prefix = get_package_prefix('rlp_sim_pkg')
    assert os.access(os.path.join(prefix, 'lib', 'rlp_sim_pkg', 'sim_node'), os.X_OK)
