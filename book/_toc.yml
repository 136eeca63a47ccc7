format: jb-book
root: intro
parts:
  - caption: The reproduction
    numbered: true
    chapters:
      - file: notebooks/01_scans
      - file: notebooks/02_segmentation
      - file: notebooks/03_network
      - file: notebooks/04_approximation
      - file: notebooks/05_grasp_rules
      - file: notebooks/06_approximation_experiment
      - file: notebooks/07_grasping_experiment
      - file: notebooks/08_everyday_objects
      - file: notebooks/09_real_recordings
  - caption: Speed, use and checks
    chapters:
      - file: notebooks/90_performance
      - file: usage
      - file: reproducibility
      - file: references
