"""The version of morphomesh (as in pyproject.toml), in a module of its own so that the parts
that print it (the command line's --version, the Abaqus writer's heading) need not import the
package's public names."""

__version__ = "0.1.0"
