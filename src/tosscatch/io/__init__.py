"""Input/output: run folders written atomically."""

from tosscatch.io.run_folder import check_writable, to_jsonable, write_run

__all__ = ["check_writable", "to_jsonable", "write_run"]
