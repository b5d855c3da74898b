"""The paper's experiments E1-E5 (Makondo et al., ICRA 2018, §V): one module each, with its
grid, its claims and its report sections. Run by ``interrobot reproduce`` without names."""

from interrobot.studies.paper import e1, e2, e3, e5  # noqa: F401  (registration)
