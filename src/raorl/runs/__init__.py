"""A run directory, one module per part: what ``raorl train`` writes there and how everything else reads it back.

::

    RUN_DIR/
      config.json                 raorl.runs.record (what it records), raorl.runs.resume (a resume checked
                                  against it), raorl.runs.upgrade (an earlier run's completed)
      metrics.jsonl               one row per seed and evaluation: scored as raorl.runs.evaluate says, read back
                                  by raorl.runs.load.read_metrics
      agent_seed<k>.safetensors   raorl.runs.files (written, and read by raorl.runs.load.load_run)
      checkpoint/                 the training state (raorl.runs.load.STATE_FILE, read by load_checkpoint)
      LOCK                        raorl.runs.lock
      tb/, learning_curve.png     for watching, written by the training loop (raorl.train)

The training loop (raorl.train) writes the run directory with these modules; the modules never import it.
"""
