"""The hil tests of a host whose kernel has no CAN, run in one VM boot.

On the host, the collected tests marked `hil` are handed to one pytest
inside the VM (run/vm.py: the host's own files, vcan up), which writes
each test's reports as JSON lines (ReportWriter), serialized as pytest
does for its own workers. The host then replays them as the tests'
results: the terminal, -r, JUnit XML and the exit code see them as if the
tests had run here. Nothing is skipped: a test the VM did not report
fails, naming why."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest


# The host's options the VM's pytest must not take: it writes no XML of its
# own (the host writes the run's) and takes its folder from the host.
_HOST_ONLY = ("--junitxml", "--junit-xml", "--basetemp", "--biped-vm-report", "--biped-vm-ids")


def _vm_safe(args) -> list[str]:
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
        elif a in _HOST_ONLY:
            skip = True
        elif not a.startswith(tuple(f"{o}=" for o in _HOST_ONLY)):
            out.append(a)
    return out


class ReportWriter:
    """In the VM: every test report, one JSON line each, for the host."""

    def __init__(self, config):
        from ..run import vm
        self.config = config
        self.file = open(config.getoption("biped_vm_report"), "a")
        vm.watch_stop_file()            # the host's Ctrl-C, through the shared folder

    def pytest_collection_modifyitems(self, config, items):
        """Only the tests the host handed over (the rest run on the host)."""
        wanted = set(Path(config.getoption("biped_vm_ids")).read_text().splitlines())
        kept = [i for i in items if i.nodeid in wanted]
        config.hook.pytest_deselected(items=[i for i in items if i.nodeid not in wanted])
        items[:] = kept

    def pytest_runtest_logreport(self, report):
        data = self.config.hook.pytest_report_to_serializable(config=self.config, report=report)
        self.file.write(json.dumps(data) + "\n")
        self.file.flush()

    def pytest_collectreport(self, report):
        if report.failed:
            self.file.write(json.dumps({"collect_failed": report.nodeid, "longrepr": str(report.longrepr)}) + "\n")
            self.file.flush()

    def pytest_unconfigure(self):
        self.file.close()


class VmDelegate:
    """On the host: decides once whether the hil tests go to the VM, runs
    them all there at the first one, and replays each one's reports."""

    def __init__(self, config):
        self.config = config
        self.items: dict[str, object] = {}
        self.reports: dict[str, list] | None = None
        self.why_missing = ""

    @pytest.hookimpl(trylast=True)
    def pytest_collection_finish(self, session):
        from ..run import vm
        from .checkout import project_problem
        if vm.in_vm() or vm.host_can_run(self.config.getoption("biped_iface")):
            return
        self.items = {i.nodeid: i for i in session.items if self._needs_can(i)}
        problem = project_problem(self.config.getoption("biped_node")) if self.items else None
        if problem:
            raise pytest.UsageError(problem)

    def _needs_can(self, item) -> bool:
        """A `hil` test, unless it asks for the in-process runner."""
        marker = item.get_closest_marker("hil")
        if marker is None:
            return False
        return (marker.kwargs.get("transport") or self.config.getoption("biped_transport")) != "inprocess"

    @pytest.hookimpl(tryfirst=True)
    def pytest_runtest_protocol(self, item, nextitem):
        if item.nodeid not in self.items:
            return None
        if self.reports is None:
            self.reports = self._run_in_vm()
        self._replay(item)
        return True

    def _argv(self, work: Path) -> list[str]:
        """The host's own command line, so that the VM's pytest collects the
        same tests under the same IDs, then keeps the hil ones (ids.txt).
        Each added option with its value after '=': pytest takes a lone
        value that names a file for a path when it looks for the rootdir."""
        (work / "ids.txt").write_text("".join(f"{i}\n" for i in self.items))
        return [sys.executable, "-m", "pytest", *_vm_safe(self.config.invocation_params.args),
                "-p", "no:cacheprovider", "-q", "--tb=no", "-rN", "--no-header", f"--basetemp={work / 'tmp'}",
                f"--biped-vm-report={work / 'reports.jsonl'}", f"--biped-vm-ids={work / 'ids.txt'}"]

    def _run_in_vm(self) -> dict[str, list]:
        from ..run import vm
        work = self.config._tmp_path_factory.getbasetemp() / "biped-hil-vm"
        work.mkdir(parents=True, exist_ok=True)
        (work / "reports.jsonl").unlink(missing_ok=True)
        tw = self.config.get_terminal_writer()
        n = len(self.items)
        tw.line(f"\nbiped-hil: {n} hil test{'s' if n != 1 else ''}: this kernel has no CAN, so they run in one VM boot "
                f"(their run folders under {work / 'tmp'})")
        try:
            rc = vm.run_in_vm(self._argv(work), [work], timeout_s=self.config.getoption("biped_vm_timeout"),
                              stop_file=work / vm.STOP_FILE, cwd=self.config.invocation_params.dir)
            self.why_missing = f"the VM's pytest ended (exit {rc}) without a result for this test; its output is above"
        except vm.VmError as e:
            self.why_missing = f"biped-hil: {e}"
        return self._read(work / "reports.jsonl")

    def _read(self, path: Path) -> dict[str, list]:
        out: dict[str, list] = {}
        if not path.exists():
            return out
        for line in path.read_text().splitlines():
            data = json.loads(line)
            if "collect_failed" in data:
                self.why_missing += f"\nin the VM, collecting {data['collect_failed']} failed:\n{data['longrepr']}"
                continue
            rep = self.config.hook.pytest_report_from_serializable(config=self.config, data=data)
            out.setdefault(rep.nodeid, []).append(rep)
        return out

    def _replay(self, item) -> None:
        ihook = item.ihook
        ihook.pytest_runtest_logstart(nodeid=item.nodeid, location=item.location)
        reports = self.reports.get(item.nodeid) or self._missing(item)
        for rep in reports:
            ihook.pytest_runtest_logreport(report=rep)
        ihook.pytest_runtest_logfinish(nodeid=item.nodeid, location=item.location)

    def _missing(self, item) -> list:
        keywords = {k: 1 for k in item.keywords}

        def report(when, outcome, longrepr=None):
            return pytest.TestReport(item.nodeid, item.location, keywords, outcome, longrepr, when)
        return [report("setup", "passed"), report("call", "failed", self.why_missing), report("teardown", "passed")]
