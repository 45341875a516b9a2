"""The benchmark's errors (shared by the in-process protocol and :mod:`auginsert.benchmark.remote`)."""


class PolicyError(RuntimeError):
    """A policy that cannot be built, or returned something the protocol does not allow."""


class PolicyTimeoutError(PolicyError):
    """A policy call that did not return within the timeout."""
