"""Thin Hydra entry points; each translates its config into library calls and prints."""

from mulvprl.conf import register_schemas
from mulvprl.resolvers import register_resolvers

# The configs use these resolvers (run directories, absolute paths) and the structured configs of
# the library's options records; register them once, on import.
register_resolvers()
register_schemas()
