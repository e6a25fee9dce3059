"""A network of loopback alone for ArduPilot SITL, which listens on every interface.

SITL opens its serial ports as TCP servers (5760 + 10·instance and up), its RC input and its
physics ports on all interfaces of the machine. Started in a network namespace of its own with
only ``lo`` up, nothing outside this process tree can reach it, and it can reach nothing.

``isolate()`` moves the calling process into a new network namespace (``unshare(2)`` with
``CLONE_NEWNET``; for a user other than root, with ``CLONE_NEWUSER`` as well, mapping the user
to root inside) and brings its loopback up (``SIOCSIFFLAGS``, what ``ip link set lo up``
does). Every socket opened and every process started afterwards lives there: the SITL
vehicles, the advisor and the setup links. Python 3.11 has no ``os.unshare``; libc's is
called through ctypes.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import fcntl
import os
import socket
import struct

CLONE_NEWNET = 0x40000000
CLONE_NEWUSER = 0x10000000
_SIOCGIFFLAGS = 0x8913
_SIOCSIFFLAGS = 0x8914
_IFF_UP = 0x1


class IsolationError(RuntimeError):
    """The process could not be given a network of its own (the reason in words)."""


def interfaces() -> list[str]:
    """The network interfaces of the calling process's namespace, by name."""
    return sorted(name for _, name in socket.if_nameindex())


def isolated() -> bool:
    """True when the calling process's namespace has no interface but loopback."""
    return interfaces() == ["lo"]


def _unshare(flags: int) -> None:
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    if libc.unshare(ctypes.c_int(flags)) != 0:
        err = ctypes.get_errno()
        raise IsolationError(f"unshare failed: {os.strerror(err)}")


def _map_user(uid: int, gid: int) -> None:
    with open("/proc/self/setgroups", "w") as f:
        f.write("deny")
    with open("/proc/self/uid_map", "w") as f:
        f.write(f"0 {uid} 1")
    with open("/proc/self/gid_map", "w") as f:
        f.write(f"0 {gid} 1")


def loopback_up() -> None:
    """Bring ``lo`` up in the calling process's namespace (no-op when it is up)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        req = struct.pack("16sH14s", b"lo", 0, b"")
        flags = struct.unpack("16sH14s", fcntl.ioctl(s.fileno(), _SIOCGIFFLAGS, req))[1]
        if not flags & _IFF_UP:
            fcntl.ioctl(s.fileno(), _SIOCSIFFLAGS, struct.pack("16sH14s", b"lo", flags | 1, b""))


def isolate() -> str:
    """Move this process into a network namespace with loopback alone; returns how.

    Already isolated: nothing is done ("already isolated"). As root: a new network namespace.
    Otherwise: a new user namespace too (the kernel must allow unprivileged user namespaces).
    Call it before starting threads (a user namespace needs a single-threaded process).

    :raises IsolationError: when the kernel refuses, with the reason and what to do.
    """
    if isolated():
        return "already isolated"
    uid, gid = os.geteuid(), os.getegid()
    try:
        if uid == 0:
            _unshare(CLONE_NEWNET)
            how = "network namespace"
        else:
            _unshare(CLONE_NEWUSER | CLONE_NEWNET)
            _map_user(uid, gid)
            how = "user and network namespace"
        loopback_up()
    except (OSError, IsolationError) as e:
        raise IsolationError(
            f"cannot isolate ArduPilot SITL on loopback ({e}); it listens on all interfaces: "
            "run as root, or inside `unshare -rn` with `ip link set lo up`"
        ) from e
    if not isolated():
        raise IsolationError(f"namespace still has interfaces {interfaces()}")
    return how
