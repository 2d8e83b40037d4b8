"""Stores of files kept between runs (caches), which no other user can plant or change.

:mod:`curvedswim.store.content` is the content store every cache goes through.
"""

from .content import ContentStore, cache_folder

__all__ = ["ContentStore", "cache_folder"]
