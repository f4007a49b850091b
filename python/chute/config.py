"""Where the client finds its server, token and CA: the argument, else the
variable (CHUTE_SERVER, CHUTE_TOKEN, CHUTE_TLS_CA), else the user's config
file, which the `chute` CLI reads too (client/client_config.h): 
$XDG_CONFIG_HOME/chute/config or ~/.config/chute/config, `key = value`
lines, `#` comments, keys server, token, tls_ca (a relative tls_ca is taken
from the file's directory). A file group or others may read is refused."""
from __future__ import annotations

import ipaddress
import os
import stat
from dataclasses import dataclass
from pathlib import Path

DEFAULT_SERVER = "127.0.0.1:50551"
KEYS = ("server", "token", "tls_ca")


class ConfigError(ValueError):
    """A bad config file or setting; the message names it."""


def config_path() -> Path | None:
    xdg = os.environ.get("XDG_CONFIG_HOME", "")
    if xdg.startswith("/"):
        return Path(xdg) / "chute" / "config"
    home = os.environ.get("HOME", "")
    return Path(home) / ".config" / "chute" / "config" if home else None


def read_config(path: Path | None = None) -> dict[str, str]:
    path = path or config_path()
    if path is None or not path.exists():
        return {}
    mode = path.stat().st_mode
    if mode & 0o077:
        raise ConfigError(f"{path} has mode {stat.S_IMODE(mode):04o}, open to group or others, and may hold a "
                          f"token: chmod 600 {path}")
    out: dict[str, str] = {}
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        t = line.strip(" \t\r")
        if not t or t.startswith("#"):
            continue
        where = f"{path}:{number}: "
        if "=" not in t:
            raise ConfigError(where + "expected 'key = value' (keys: server, token, tls_ca)")
        key, value = (s.strip(" \t\r") for s in t.split("=", 1))
        if not value:
            raise ConfigError(where + f"{key} has no value")
        if key not in KEYS:
            raise ConfigError(where + f"unknown key '{key}' (keys: server, token, tls_ca)")
        if key == "tls_ca" and not Path(value).is_absolute():
            value = str(path.parent / value)
        out[key] = value
    return out


@dataclass(frozen=True)
class Settings:
    server: str
    token: str
    tls_ca: str  # "" is plain TCP


def host_of(address: str) -> str:
    """As server/loopback_address.cc: the host of HOST:PORT, [V6]:PORT, dns:///HOST:PORT, ipv4:HOST:PORT."""
    if address.startswith(("unix:", "unix-abstract:")):
        return ""
    for scheme in ("dns:///", "dns:", "ipv4:", "ipv6:"):
        if address.startswith(scheme):
            address = address[len(scheme):]
            break
    if address.startswith("["):
        return address[1:].split("]", 1)[0]
    if address.count(":") == 1:
        address = address.rsplit(":", 1)[0]
    return address


def is_loopback(address: str) -> bool:
    if address.startswith(("unix:", "unix-abstract:")):
        return True
    host = host_of(address).lower()
    if host in ("localhost", "localhost."):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def resolve(server: str | None = None, token: str | None = None, tls_ca: str | None = None) -> Settings:
    server = server or os.environ.get("CHUTE_SERVER") or None
    token = token if token is not None else (os.environ.get("CHUTE_TOKEN") or None)
    tls_ca = tls_ca if tls_ca is not None else (os.environ.get("CHUTE_TLS_CA") or None)
    if server is None or token is None or tls_ca is None:
        config = read_config()
        server = server or config.get("server")
        token = token if token is not None else config.get("token")
        tls_ca = tls_ca if tls_ca is not None else config.get("tls_ca")
    s = Settings(server or DEFAULT_SERVER, token or "", str(tls_ca or ""))
    if any(not (0x21 <= ord(c) <= 0x7E) for c in s.token):
        raise ConfigError("the token holds a space or a character that is not printable ASCII")
    if s.token and not s.tls_ca and not is_loopback(s.server):
        raise ConfigError(f"refusing to send the token to {s.server} over plain TCP: give tls_ca (the CA of "
                          "chuted's --tls-cert), or reach chuted on loopback (ssh -L 50551:127.0.0.1:50551 HOST)")
    return s
