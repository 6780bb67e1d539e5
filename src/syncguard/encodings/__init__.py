"""SMT encodings of bounded-horizon planning and the solver back ends that answer them (the
only layer that imports a solver: z3 in ``z3_backend``, python-sat in ``sat_backend``)."""

from syncguard.encodings.decode import decode_plan
from syncguard.encodings.sat_backend import SatSession, pysat_version
from syncguard.encodings.session import Answer, Reader, Session, Status
from syncguard.encodings.unrolling import Group, Unrolling
from syncguard.encodings.z3_backend import Z3Session, z3_version

__all__ = [
    "Answer",
    "Group",
    "Reader",
    "SatSession",
    "Session",
    "Status",
    "Unrolling",
    "Z3Session",
    "decode_plan",
    "pysat_version",
    "z3_version",
]
