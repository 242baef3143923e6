"""Thin Hydra entry points; each instantiates configured parts and calls the library."""

from mulvprl.resolvers import register_resolvers

# The configs use these resolvers (run directories, absolute paths); register them once, on import.
register_resolvers()
