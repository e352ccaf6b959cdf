"""rlf.judge: what only the grading machine runs; none of it ships to a student's kernel.

Grading is split at a trust boundary, and this folder is the trusted side of it: the assign
pipeline that builds the student notebooks and the grader's master files, the build's checks,
the planner and the judge of submissions, the solvers that compute the expected answers, and
the gradebook.  The student wheel leaves the whole folder out (``tools/build_wheel.py``), and
``tests/py/test_grading_boundary.py`` checks that it does and that nothing in
:mod:`rlf.grading` (the side that ships) imports it.  Imports go one way: this side uses
:mod:`rlf.grading`, never the reverse.
"""
