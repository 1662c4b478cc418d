"""Send a workflow job's output, warnings and errors to its Snakemake log file."""

import contextlib
import logging
import sys


@contextlib.contextmanager
def job_log(path):
    with open(path, "w") as fh, contextlib.redirect_stdout(fh), contextlib.redirect_stderr(fh):
        logging.basicConfig(stream=fh, level=logging.INFO, force=True,
                            format="%(asctime)s %(levelname)s %(name)s: %(message)s")
        try:
            yield
        except Exception:
            import traceback

            traceback.print_exc(file=fh)
            raise
        finally:
            sys.stdout.flush()
