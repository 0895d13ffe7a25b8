"""The shared base of the native vector envs: the default number of threads under cgroup limits."""

from envs.vector.base import MAX_THREADS, THREAD_MIN_ENVS, cpu_quota, default_threads


def _write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + "\n")


def test_no_cgroup_files_no_limit(tmp_path):
    assert cpu_quota(str(tmp_path), str(tmp_path / "none")) is None
    assert 1 <= default_threads(THREAD_MIN_ENVS) <= MAX_THREADS
    assert default_threads(THREAD_MIN_ENVS - 1) == 1


def test_cgroup_v1_quota(tmp_path):
    none = str(tmp_path / "none")
    _write(tmp_path / "cpu" / "cpu.cfs_period_us", "100000")
    _write(tmp_path / "cpu" / "cpu.cfs_quota_us", "-1")
    assert cpu_quota(str(tmp_path), none) is None
    _write(tmp_path / "cpu" / "cpu.cfs_quota_us", "150000")
    assert cpu_quota(str(tmp_path), none) == 2  # 1.5 CPUs, rounded up
    # the process's own v1 cgroup, tighter than the root's
    _write(tmp_path / "cpu" / "job" / "cpu.cfs_period_us", "100000")
    _write(tmp_path / "cpu" / "job" / "cpu.cfs_quota_us", "50000")
    proc = tmp_path / "self_cgroup"
    _write(proc, "4:cpu,cpuacct:/job\n1:name=systemd:/")
    assert cpu_quota(str(tmp_path), str(proc)) == 1


def test_cgroup_v2_takes_the_tightest_ancestor(tmp_path):
    proc = tmp_path / "self_cgroup"
    _write(proc, "0::/jobs/job1")
    _write(tmp_path / "cpu" / "cpu.cfs_quota_us", "900000")  # v1 files are ignored where v2 answers
    _write(tmp_path / "cpu" / "cpu.cfs_period_us", "100000")
    _write(tmp_path / "cpu.max", "max 100000")
    _write(tmp_path / "jobs" / "job1" / "cpu.max", "max 100000")
    assert cpu_quota(str(tmp_path), str(proc)) is None  # unlimited all the way up
    _write(tmp_path / "jobs" / "cpu.max", "300000 100000")  # the parent limits its children
    assert cpu_quota(str(tmp_path), str(proc)) == 3
    _write(tmp_path / "jobs" / "job1" / "cpu.max", "50000 100000")
    assert cpu_quota(str(tmp_path), str(proc)) == 1
    _write(tmp_path / "jobs" / "job1" / "cpu.max", "garbage")
    assert cpu_quota(str(tmp_path), str(proc)) == 3
