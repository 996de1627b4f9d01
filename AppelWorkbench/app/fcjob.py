"""The render job inside freecadcmd: settings come from the TOML file named by $APPEL_JOB.

    APPEL_JOB=job.toml freecadcmd -c "import sys; sys.path.insert(0,'<repo>'); from AppelWorkbench.app import fcjob; fcjob.main()"

freecadcmd re-parses extra arguments as files to open, so nothing goes on its command line; and a
failing script would exit 0, so main() always leaves through sys.exit with our exit code.
"""

import os
import sys
import traceback


def main():
    from ..engine.errors import AppelError, InputError

    try:
        path = os.environ.get("APPEL_JOB")
        if not path:
            raise InputError("set APPEL_JOB to the path of a job .toml file (the settings of `appel render --job`)")
        from .job import job_from_settings, read_toml, run_job

        out = run_job(job_from_settings(read_toml(path)))
        for p in out.written:
            print(p)
    except AppelError as e:
        print(f"appel: error: {e}", file=sys.stderr)
        sys.stderr.flush()
        sys.exit(e.exit_code)
    except SystemExit:
        raise
    except BaseException:
        traceback.print_exc()
        sys.stderr.flush()
        sys.exit(1)
    sys.stdout.flush()
    sys.exit(0)
