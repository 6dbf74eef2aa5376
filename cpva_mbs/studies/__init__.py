"""Running many cases: result cache (runner, executors and reports come with the study issue)."""
from cpva_mbs.studies.cache import ResultCache, cache_key, default_cache_dir

__all__ = ["ResultCache", "cache_key", "default_cache_dir"]
