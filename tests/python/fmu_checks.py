"""Checks shared by the FMU test scripts (imported from beside them)."""

import contextlib
import io

import fmpy


def assert_refused(fmu, cases, **simulate_options):
    """Each (start_values, message) case makes FMPy's simulate_fmu fail, and the FMU's
    log, which FMPy prints, names the reason: `message` is in it."""
    for start, message in cases:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            try:
                fmpy.simulate_fmu(fmu, start_values=start, **simulate_options)
                raised = None
            except Exception as e:  # FMPy raises FMICallException
                raised = e
        assert raised is not None, f"{start} was accepted"
        assert message in out.getvalue(), f"{start}: FMU log lacks {message!r}:\n{out.getvalue()}"
        print(f"{start}: refused ({message})")
