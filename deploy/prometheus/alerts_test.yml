# Unit tests of alerts.yml: `promtool test rules alerts_test.yml` (run by
# deploy/validate.py). Synthetic series, one sample per minute.
rule_files:
  - alerts.yml
evaluation_interval: 1m

tests:
  - interval: 1m
    input_series:
      - series: 'up{job="tof-server", instance="pod-a:9464"}'
        values: '1 1 0 0 0 0'
      - series: 'up{job="tof-server", instance="pod-b:9464"}'
        values: '1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 2m
        alertname: TofServerDown
        exp_alerts: []          # down, but not yet for 1 m
      - eval_time: 4m
        alertname: TofServerDown
        exp_alerts:
          - exp_labels: {severity: critical, job: tof-server, instance: "pod-a:9464"}
            exp_annotations:
              summary: "tof-server pod-a:9464 is not being scraped"

  # 10 % of frames fail: fires after 5 m. 1 % fails: silent.
  - interval: 1m
    input_series:
      - series: 'tof_frames_total{status="ok", instance="a"}'
        values: '0+90x20'
      - series: 'tof_frames_total{status="error", instance="a"}'
        values: '0+10x20'
    alert_rule_test:
      - eval_time: 15m
        alertname: TofFrameErrorRatioHigh
        exp_alerts:
          - exp_labels: {severity: warning}
            exp_annotations:
              summary: "more than 5 % of frames end in an error"
  - interval: 1m
    input_series:
      - series: 'tof_frames_total{status="ok", instance="a"}'
        values: '0+99x20'
      - series: 'tof_frames_total{status="error", instance="a"}'
        values: '0+1x20'
    alert_rule_test:
      - eval_time: 15m
        alertname: TofFrameErrorRatioHigh
        exp_alerts: []

  # Half the frames take 0.1..0.5 s: p99 ~ 0.49 s > 0.1 s. All under 50 ms: silent.
  - interval: 1m
    input_series:
      - series: 'tof_stage_duration_seconds_bucket{stage="total", le="0.05"}'
        values: '0+100x30'
      - series: 'tof_stage_duration_seconds_bucket{stage="total", le="0.1"}'
        values: '0+100x30'
      - series: 'tof_stage_duration_seconds_bucket{stage="total", le="0.5"}'
        values: '0+200x30'
      - series: 'tof_stage_duration_seconds_bucket{stage="total", le="+Inf"}'
        values: '0+200x30'
      - series: 'tof_queue_wait_seconds_bucket{le="0.01"}'
        values: '0+200x30'
      - series: 'tof_queue_wait_seconds_bucket{le="+Inf"}'
        values: '0+200x30'
    alert_rule_test:
      - eval_time: 25m
        alertname: TofFrameLatencyP99High
        exp_alerts:
          - exp_labels: {severity: warning}
            exp_annotations:
              summary: "p99 frame time above 100 ms: add replicas or cores"
      - eval_time: 25m
        alertname: TofQueueWaitP95High
        exp_alerts: []

  # Frames wait 0.1..1 s for a worker: queue-wait alert fires.
  - interval: 1m
    input_series:
      - series: 'tof_queue_wait_seconds_bucket{le="0.01"}'
        values: '0+10x30'
      - series: 'tof_queue_wait_seconds_bucket{le="0.1"}'
        values: '0+20x30'
      - series: 'tof_queue_wait_seconds_bucket{le="1"}'
        values: '0+100x30'
      - series: 'tof_queue_wait_seconds_bucket{le="+Inf"}'
        values: '0+100x30'
    alert_rule_test:
      - eval_time: 25m
        alertname: TofQueueWaitP95High
        exp_alerts:
          - exp_labels: {severity: warning}
            exp_annotations:
              summary: "p95 queue wait above 50 ms: the worker pool is saturated"

  # One replica loses its calibration store for 4 m; the other keeps it.
  - interval: 1m
    input_series:
      - series: 'tof_calibration_store_up{job="tof-server", instance="pod-a:9464"}'
        values: '1 0 0 0 0 1'
      - series: 'tof_calibration_store_up{job="tof-server", instance="pod-b:9464"}'
        values: '1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 2m
        alertname: TofCalibrationStoreDown
        exp_alerts: []          # down, but not yet for 2 m
      - eval_time: 4m
        alertname: TofCalibrationStoreDown
        exp_alerts:
          - exp_labels: {severity: warning, job: tof-server, instance: "pod-a:9464"}
            exp_annotations:
              summary: "tof-server pod-a:9464 cannot reach its calibration store"
      - eval_time: 5m
        alertname: TofCalibrationStoreDown
        exp_alerts: []          # back

  # Notifications arrive in 0.5..2 s: p99 above 1 s. All within 0.1 s: silent.
  - interval: 1m
    input_series:
      - series: 'tof_calibration_store_notify_lag_seconds_bucket{le="0.1"}'
        values: '0+10x40'
      - series: 'tof_calibration_store_notify_lag_seconds_bucket{le="0.5"}'
        values: '0+10x40'
      - series: 'tof_calibration_store_notify_lag_seconds_bucket{le="2"}'
        values: '0+20x40'
      - series: 'tof_calibration_store_notify_lag_seconds_bucket{le="+Inf"}'
        values: '0+20x40'
    alert_rule_test:
      - eval_time: 35m
        alertname: TofCalibrationNotifyLagHigh
        exp_alerts:
          - exp_labels: {severity: warning}
            exp_annotations:
              summary: "p99 calibration change propagation above 1 s"
  - interval: 1m
    input_series:
      - series: 'tof_calibration_store_notify_lag_seconds_bucket{le="0.1"}'
        values: '0+20x40'
      - series: 'tof_calibration_store_notify_lag_seconds_bucket{le="+Inf"}'
        values: '0+20x40'
    alert_rule_test:
      - eval_time: 35m
        alertname: TofCalibrationNotifyLagHigh
        exp_alerts: []
