"""A local Ray started by `--backend ray` listens on the loopback interface only."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is not installed"),
    pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc"),
]

# Runs in a fresh process: starts Ray as embevo does, runs one task so that a worker exists,
# then prints the address of every TCP socket that the process tree listens on.
PROBE = """
import ipaddress, json, os, sys
{before}
from embevo.experiment.ray_backend import start_ray
start_ray(1)
import ray
ray.get(ray.remote(lambda: 1).remote())

def children():
    parents = {{}}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = open(f"/proc/{{entry}}/stat").read()
            except OSError:
                continue
            parents[int(entry)] = int(stat.rsplit(")", 1)[1].split()[1])
    tree, grew = {{os.getpid()}}, True
    while grew:
        new = {{p for p, parent in parents.items() if parent in tree}} - tree
        tree |= new
        grew = bool(new)
    return tree

inodes = set()
for pid in children():
    try:
        for fd in os.listdir(f"/proc/{{pid}}/fd"):
            link = os.readlink(f"/proc/{{pid}}/fd/{{fd}}")
            if link.startswith("socket:["):
                inodes.add(link[8:-1])
    except OSError:
        pass

def address(hex_ip):
    raw = bytes.fromhex(hex_ip)
    raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
    return str(ipaddress.ip_address(raw))

listening = []
for table in ("/proc/net/tcp", "/proc/net/tcp6"):
    for line in open(table).read().splitlines()[1:]:
        fields = line.split()
        if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
            listening.append(address(fields[1].split(":")[0]))
ray.shutdown()
print(json.dumps(listening))
"""


def loopback(text: str) -> bool:
    import ipaddress

    ip = ipaddress.ip_address(text)
    mapped = getattr(ip, "ipv4_mapped", None)
    return ip.is_loopback or (mapped is not None and mapped.is_loopback)


@pytest.mark.parametrize("ray_imported_first", [False, True])
def test_a_local_ray_listens_on_loopback_only(ray_imported_first, tmp_path):
    code = PROBE.format(before="import ray" if ray_imported_first else "")
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=180, env=env
    )
    assert done.returncode == 0, done.stderr[-2000:]
    listening = json.loads(done.stdout.strip().splitlines()[-1])
    assert listening, "found no listening socket of Ray's processes"
    assert [a for a in listening if not loopback(a)] == []
