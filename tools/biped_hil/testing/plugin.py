"""The pytest plugin (entry point `biped_hil` in group pytest11): fixtures
that start HIL sessions for a user's own tests, the `hil` marker, and the
VM for hosts without CAN (vmrun.py). docs/writing-tests.md is its guide.

The harness's modules read the project's checkout at import, so this one
imports them only once the options have said where the checkout is."""
from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

import pytest

from .. import paths as _paths_module     # only ROOT_ENV is read before the options
from .checkout import no_iface, project_problem

NODES, TRANSPORTS = ("host", "m4"), ("socketcan", "inprocess")
SESSIONS_KEY = pytest.StashKey[list]()


# The command line's options: (flag, argparse keywords); docs/writing-tests.md lists them from here.
OPTIONS = (
    ("--biped-node", {"default": "host", "help": "the node: host (build/biped-fw) or m4 (the ELF on QEMU)"}),
    ("--biped-transport", {"default": "socketcan", "help": "socketcan (default) or inprocess"}),
    ("--biped-iface", {"default": "vcan0", "help": "the CAN FD interface of SocketCAN sessions"}),
    ("--biped-keep", {"action": "store_true",
                      "help": "keep every session's folder (default: a failed test's only)"}),
    ("--biped-root", {"default": None, "help": "the project's checkout, with build/ (default: the package's "
                      "own; env BIPED_HIL_ROOT)"}),
    ("--biped-vm-timeout", {"type": float, "default": 3600.0,
                            "help": "seconds the VM run of the hil tests may take"}),
)


def pytest_addoption(parser):
    g = parser.getgroup("biped-hil", "HIL sessions of the biped node and plant (biped_hil)")
    for flag, kwargs in OPTIONS:
        g.addoption(flag, **kwargs)
    # Inside the VM: where the run's reports go, for the host to replay (vmrun.py).
    g.addoption("--biped-vm-report", default=None, help=argparse.SUPPRESS)
    g.addoption("--biped-vm-ids", default=None, help=argparse.SUPPRESS)


@pytest.hookimpl(tryfirst=True)
def pytest_load_initial_conftests(early_config, parser, args):
    """--biped-root before any conftest imports the harness."""
    root = early_config.known_args_namespace.biped_root
    if root:
        os.environ[_paths_module.ROOT_ENV] = str(Path(root).resolve())
        if _paths_module.ROOT != Path(root).resolve():
            import importlib
            importlib.reload(_paths_module)


def pytest_configure(config):
    config.addinivalue_line("markers", "hil(**options): a HIL test over SocketCAN; on a host without CAN the "
                            "biped_hil plugin runs it in a VM. Its options configure the `hil` fixture.")
    node, transport = config.getoption("biped_node"), config.getoption("biped_transport")
    if node not in NODES:
        raise pytest.UsageError(f"--biped-node {node}: the node is host or m4")
    if transport not in TRANSPORTS:
        raise pytest.UsageError(f"--biped-transport {transport}: the transport is socketcan or inprocess")
    if node == "m4" and transport != "socketcan":
        raise pytest.UsageError("--biped-node m4 runs over SocketCAN: drop --biped-transport inprocess")
    if config.getoption("biped_vm_report"):
        from .vmrun import ReportWriter
        config.pluginmanager.register(ReportWriter(config), "biped_hil_vm_report")
    else:
        from .vmrun import VmDelegate
        config.pluginmanager.register(VmDelegate(config), "biped_hil_vm")


class _Factory:
    """hil_session: starts sessions for one test, stops them after it."""

    def __init__(self, request, tmp_path: Path):
        self.request, self.tmp_path, self.sessions = request, tmp_path, []
        request.node.stash[SESSIONS_KEY] = self.sessions

    def __call__(self, **options):
        cfg = self.request.config
        problem = project_problem(options.get("node") or cfg.getoption("biped_node"))
        if problem:              # first: the harness's modules read the checkout at import
            pytest.fail(problem, pytrace=False)
        from .handle import Hil
        from .options import HilError, SessionOptions
        try:
            opts = SessionOptions.of(options).with_defaults(cfg.getoption("biped_node"),
                                                            cfg.getoption("biped_transport"),
                                                            cfg.getoption("biped_iface"))
        except HilError as e:
            pytest.fail(f"biped-hil: {e}", pytrace=False)
        out = self.tmp_path / f"session{len(self.sessions)}"
        try:
            h = Hil.start(opts, out)
        except HilError as e:
            pytest.fail(f"biped-hil: {e}", pytrace=False)
        self.sessions.append(h)
        return h

    def close(self, passed: bool) -> None:
        for h in self.sessions:
            h.stop()
            if passed and not self.request.config.getoption("biped_keep"):
                shutil.rmtree(h.out, ignore_errors=True)


_PASSED_KEY = pytest.StashKey[bool]()


@pytest.fixture
def hil_session(request, tmp_path):
    """A factory: `hil_session(scenario=..., push_n=..., key=True, ...)`
    starts a session and returns its handle (biped_hil.testing.Hil); the
    options are SessionOptions' fields. Each is stopped after the test."""
    factory = _Factory(request, tmp_path)
    yield factory
    factory.close(request.node.stash.get(_PASSED_KEY, False))


@pytest.fixture
def hil(request, hil_session):
    """A session started with the options of the test's `hil` marker,
    e.g. `@pytest.mark.hil(scenario="walk", duration_s=3)`."""
    marker = request.node.get_closest_marker("hil")
    return hil_session(**(marker.kwargs if marker else {}))


@pytest.fixture(scope="session")
def hil_iface(request) -> str:
    """The SocketCAN interface, checked to be there, for a test (or a
    module's fixture) that starts programs itself."""
    from ..run import vm
    iface = request.config.getoption("biped_iface")
    if not vm.host_can_run(iface):
        pytest.fail(f"biped-hil: {no_iface(iface)}", pytrace=False)
    return iface


@pytest.fixture
def hil_bus(hil_iface):
    """A factory of python-can CAN FD buses on the interface, `hil_bus(ids)`
    (ids: only those 11-bit IDs), each shut down after the test."""
    import can
    buses = []

    def open_bus(ids=None):
        filters = [{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in ids] if ids else None
        buses.append(can.Bus(interface="socketcan", channel=hil_iface, fd=True, can_filters=filters))
        return buses[-1]
    yield open_bus
    for b in buses:
        b.shutdown()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A failed phase's report gains each session's figures, its last
    frames and the paths of its files."""
    outcome = yield
    rep = outcome.get_result()
    if rep.when == "call":
        item.stash[_PASSED_KEY] = rep.passed
    sessions = item.stash.get(SESSIONS_KEY, [])
    if rep.failed and sessions:
        for k, h in enumerate(sessions):
            text = h.report()
            rep.sections.append((f"biped-hil session {k}", text))
            prop = (f"biped_hil_session_{k}", str(h.out))
            rep.user_properties.append(prop)
            if prop not in item.user_properties:       # JUnit XML takes the teardown report's
                item.user_properties.append(prop)
