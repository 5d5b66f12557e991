"""Ed25519 keys and signatures for episode logs (the ``sign`` extra: the ``cryptography`` package).

**What a signature proves.**  A signed log (:class:`rawsafe.EpisodeLog` with a :class:`Signer`) carries, after
every few steps and always after its final record, a signature of the hash chain up to there.  With the public
key, ``rawsafe verify LOG --key PUBLIC`` detects any change to a signed record, a resealed chain, a log cut
short and one signed by another key: the records are exactly what the holder of the private key recorded.  It
does not prove that the scans were true, that the poses were where the robot was, or that the recorder ran the
planner it names -- whoever holds the key can sign fabricated evidence.  Closing that needs the evidence signed
where it is made: a key inside the sensor (each scan signed as it leaves the lidar) or a signed manifest of the
recorded bag, checked against the log's scans.

Keys are PEM files: the private key PKCS#8 (unencrypted, written with mode 0600), the public key
SubjectPublicKeyInfo; the key id is the first 16 hex digits of the SHA-256 of the raw 32-byte public key.
Signature checking sits outside the trusted core (which stays numpy + standard library): the core's
:func:`rawsafe.core.episode.verify_episode` calls the check this module builds.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

from ._extras import require
from .errors import InvalidArgument

PRIVATE_KEY_FILE = "rawsafe-ed25519-private.pem"
PUBLIC_KEY_FILE = "rawsafe-ed25519-public.pem"


def _serialization():
    require("sign")
    from cryptography.hazmat.primitives import serialization
    from cryptography.hazmat.primitives.asymmetric import ed25519

    return serialization, ed25519


def key_id_of(public_key) -> str:
    """The key id (16 hex digits) of an Ed25519 public key."""
    serialization, _ = _serialization()
    raw = public_key.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)
    return hashlib.sha256(raw).hexdigest()[:16]


def generate_key_pair(out: str | Path) -> tuple[Path, Path]:
    """Write a new key pair into the folder ``out`` (created if missing): PRIVATE_KEY_FILE (mode 0600) and
    PUBLIC_KEY_FILE.  Refuses to overwrite an existing private key."""
    serialization, ed25519 = _serialization()
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    private, public = folder / PRIVATE_KEY_FILE, folder / PUBLIC_KEY_FILE
    if private.exists():
        raise InvalidArgument(str(private), "exists already: a key pair is never overwritten (choose another --out)")
    key = ed25519.Ed25519PrivateKey.generate()
    pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                            serialization.NoEncryption())
    fd = os.open(private, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(pem)
    public.write_bytes(key.public_key().public_bytes(serialization.Encoding.PEM,
                                                     serialization.PublicFormat.SubjectPublicKeyInfo))
    return private, public


class Signer:
    """Signs with an Ed25519 private key read from a PEM file (what :class:`rawsafe.EpisodeLog` takes)."""

    def __init__(self, private_key) -> None:
        self._key = private_key
        self.key_id = key_id_of(private_key.public_key())

    @classmethod
    def from_file(cls, path: str | Path) -> Signer:
        serialization, ed25519 = _serialization()
        key = _load(path, serialization.load_pem_private_key, "an Ed25519 private key", password=None)
        if not isinstance(key, ed25519.Ed25519PrivateKey):
            raise InvalidArgument(str(path), f"is a {type(key).__name__}, not an Ed25519 private key")
        return cls(key)

    def sign(self, message: bytes) -> bytes:
        return self._key.sign(message)


def signature_check(public_key_path: str | Path) -> tuple[Callable[[bytes, bytes], bool], str]:
    """(check, key id) for :func:`rawsafe.core.episode.verify_episode`: ``check(message, signature)`` is True
    when the signature verifies with the public key in ``public_key_path``."""
    serialization, ed25519 = _serialization()
    from cryptography.exceptions import InvalidSignature

    key = _load(public_key_path, serialization.load_pem_public_key, "an Ed25519 public key")
    if not isinstance(key, ed25519.Ed25519PublicKey):
        raise InvalidArgument(str(public_key_path), f"is a {type(key).__name__}, not an Ed25519 public key")

    def check(message: bytes, signature: bytes) -> bool:
        try:
            key.verify(signature, message)
        except InvalidSignature:
            return False
        return True

    return check, key_id_of(key)


def _load(path: str | Path, loader, what: str, **kwargs):
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InvalidArgument(str(p), f"cannot be read ({exc.strerror or exc})") from None
    try:
        return loader(data, **kwargs)
    except (ValueError, TypeError) as exc:
        raise InvalidArgument(str(p), f"is not {what} in PEM form ({exc})") from None
