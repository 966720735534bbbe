"""The robustness battery: hostile input and faults, one test module per class of issue 13.

Every case ends with exit code 0 and correct results, or exit code 2 and one line naming the
culprit; never a traceback, a segfault, a hang or a silently wrong result.

=============================== ==========================================================
``test_silently_wrong.py``      class 1: results that would be quietly wrong
``test_damaged_files.py``       class 2: files that would crash a command
``test_sizes.py``               class 3: sizes that cannot fit or cannot be placed
``test_os_errors.py``           class 4: operating-system errors for ``--out``
``test_validation.py``          class 5: options and files validated everywhere
``test_orphans.py``             class 6: workers that outlive their study
``test_rules_as_documented.py`` class 7: the rules do what ``docs/model.md`` says
``test_resume.py``              class 8 (issue 16): ``--resume`` takes the stored options
``test_kills.py``               SIGKILL at every kind of point of a run and a study
``test_seals.py``               class 9 (issue 35): edited files refused by every reader
``test_links.py``               class 10 (issue 35): nothing written through a link
``test_stuck_runs.py``          class 11 (issue 35): a run whose metrics changed is redone
``test_cluster.py``             class 12 (issue 35): a study on a two-node Ray cluster
=============================== ==========================================================

To extend the battery, add a case to the parametrised list of its class (each list says what
a case is); a new class gets a module of its own. ``faults.py`` is the tool that kills a
command at a chosen file write.
"""
