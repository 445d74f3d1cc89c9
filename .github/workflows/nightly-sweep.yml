# Example: a nightly Monte-Carlo robustness sweep of Fig. 1 (1500 runs of 60 s). The job fails when
# the pass rate is below the sweep's require_pass_rate (hsavctl exits 1) and reports either way:
# --summary-md writes the pass rates, gates and worst runs to the job's step summary, --junit a
# JUnit file that the test-report step turns into a check listing every failing vehicle with the
# criteria it violated. The sweep folder holds only the failing runs' time series (a sampled
# sweep's default, outputs.timeseries: failed), so all of it is uploaded. A killed or timed-out job can be finished by re-running with --resume on the same
# folder (the cache steps keep results/ between attempts of the same workflow run).
name: nightly-sweep

on:
  schedule:
    - cron: "17 2 * * *"          # 02:17 UTC every night
  workflow_dispatch:
    inputs:
      sweep:
        description: "Sweep file"
        default: scenarios/sweeps/fig1-monte-carlo.yaml

concurrency:
  group: nightly-sweep
  cancel-in-progress: false

jobs:
  sweep:
    runs-on: ubuntu-latest
    timeout-minutes: 120
    permissions:
      contents: read
      checks: write                 # the test-report step publishes a check
    env:
      SWEEP: ${{ github.event.inputs.sweep || 'scenarios/sweeps/fig1-monte-carlo.yaml' }}
      HSAVCTL_CACHE_DIR: ${{ github.workspace }}/.hsavctl-cache   # numba code and network fits, keyed by source hash
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip

      - name: Install
        run: pip install -e ".[dask]"

      - name: numba cache
        uses: actions/cache@v4
        with:
          path: .hsavctl-cache
          key: numba-${{ runner.os }}-${{ hashFiles('hsavctl/**/*.py', 'pyproject.toml') }}

      - name: Restore the runs of an earlier attempt
        uses: actions/cache/restore@v4
        with:
          path: results/nightly
          key: sweep-${{ github.run_id }}-${{ github.run_attempt }}
          restore-keys: sweep-${{ github.run_id }}-

      - name: Check the sweep file
        run: hsavctl validate "$SWEEP" && hsavctl sweep "$SWEEP" --dry-run | head -n 1

      - name: Sweep
        id: sweep
        # --resume: a re-run attempt keeps the runs the previous attempt finished
        run: |
          name=$(python -c "import sys, yaml; print(yaml.safe_load(open(sys.argv[1]))['name'])" "$SWEEP")
          echo "SWEEP_DIR=results/nightly/$name" >> "$GITHUB_ENV"
          hsavctl sweep "$SWEEP" --out results/nightly --workers "$(nproc)" --no-recording --resume \
            --junit results/nightly/junit.xml --summary-md "$GITHUB_STEP_SUMMARY"

      - name: Test report
        if: always()
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: results/nightly/junit.xml
          check_name: nightly-sweep vehicles
          include_passed: false

      - name: Save the runs for a re-run attempt
        if: always()
        uses: actions/cache/save@v4
        with:
          path: results/nightly
          key: sweep-${{ github.run_id }}-${{ github.run_attempt }}

      - name: Upload
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: nightly-sweep-${{ github.run_id }}
          if-no-files-found: ignore
          path: |
            ${{ env.SWEEP_DIR }}
            results/nightly/junit.xml
