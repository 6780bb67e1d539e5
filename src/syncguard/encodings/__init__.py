"""SMT encodings of bounded-horizon planning (the only layer that imports z3)."""

from syncguard.encodings.decode import decode_plan
from syncguard.encodings.unrolling import Group, Unrolling
from syncguard.encodings.z3_backend import Answer, Z3Session, z3_version

__all__ = ["Answer", "Group", "Unrolling", "Z3Session", "decode_plan", "z3_version"]
