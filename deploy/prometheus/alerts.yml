# Alerting rules for the reconstruction service. Checked with
# `promtool check rules` by deploy/validate.py.
groups:
  - name: tof-server
    rules:
      - alert: TofServerDown
        expr: up{job="tof-server"} == 0
        for: 1m
        labels:
          severity: critical
        annotations:
          summary: "tof-server {{ $labels.instance }} is not being scraped"

      - alert: TofFrameErrorRatioHigh
        # More than 5 % of frames failed over the last 5 minutes.
        expr: |
          sum(rate(tof_frames_total{status="error"}[5m]))
            / clamp_min(sum(rate(tof_frames_total[5m])), 1e-9) > 0.05
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "more than 5 % of frames end in an error"

      - alert: TofFrameLatencyP99High
        # End-to-end per-frame server time (queue wait excluded) above 100 ms.
        expr: |
          histogram_quantile(0.99,
            sum by (le) (rate(tof_stage_duration_seconds_bucket{stage="total"}[5m]))) > 0.1
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "p99 frame time above 100 ms: add replicas or cores"

      - alert: TofQueueWaitP95High
        # Frames wait for a worker: the pod is saturated. Only frames that
        # go to the pool wait there (larger than --inline-frame-subpixels,
        # or all with --inline-frame-subpixels 0); small frames run on the
        # gRPC thread that read them and wait, if at all, in the transport.
        expr: |
          histogram_quantile(0.95,
            sum by (le) (rate(tof_queue_wait_seconds_bucket[5m]))) > 0.05
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "p95 queue wait above 50 ms: the worker pool is saturated"

      - alert: TofCalibrationStoreDown
        # The replica cannot write to its calibration store (PostgreSQL down
        # or unreachable): calibration writes fail and tof.v1.CalibrationService
        # reports NOT_SERVING; reconstruction goes on from cached calibrations.
        expr: tof_calibration_store_up == 0
        for: 2m
        labels:
          severity: warning
        annotations:
          summary: "tof-server {{ $labels.instance }} cannot reach its calibration store"

      - alert: TofCalibrationNotifyLagHigh
        # Changes reach the other replicas later than the store's 1 s promise.
        expr: |
          histogram_quantile(0.99,
            sum by (le) (rate(tof_calibration_store_notify_lag_seconds_bucket[10m]))) > 1
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "p99 calibration change propagation above 1 s"
