# An Open Job Description job template (https://github.com/OpenJobDescription) rendering a
# frame list with pathspace, one task per chunk of frames (the TASK_CHUNKING extension).
# Run locally:
#   openjd run farm/openjd/pathspace-frames.yaml --extensions TASK_CHUNKING \
#     -p Scene=$PWD/scenes/cornell-box.xml -p Edits=$PWD/docs/examples/cornell-box.edits.json \
#     -p Frames=1-4 -p ChunkSize=2 -p Output=$PWD/out/shot_####.exr
# Progress reaches the runtime as `openjd_progress:` / `openjd_status:` lines on stderr.
specificationVersion: 'jobtemplate-2023-09'
extensions:
- TASK_CHUNKING
name: pathspace frames {{Param.Frames}}
description: Render frames of a pathspace scene with an edit document, in chunks.
parameterDefinitions:
- name: Scene
  type: PATH
  objectType: FILE
  dataFlow: IN
  description: The Mitsuba 3 XML scene.
- name: Edits
  type: PATH
  objectType: FILE
  dataFlow: IN
  description: The edit document (*.edits.json) whose keyframes the frames evaluate.
- name: Frames
  type: STRING
  default: "1-4"
  description: The frames, as an Open Job Description range expression (1-100, 1,3,7-20:2).
- name: ChunkSize
  type: INT
  default: 1
  minValue: 1
  description: Frames per task.
- name: Output
  type: PATH
  dataFlow: OUT
  description: The output name; its run of '#' becomes the frame number (out_####.exr).
- name: Pathspace
  type: STRING
  default: pathspace
  description: The pathspace binary (a name on PATH or a path).
- name: Integrator
  type: STRING
  default: pt
  allowedValues: [pt, lt, sppm, bdpt]
- name: Spp
  type: INT
  default: 64
  minValue: 1
  description: Samples per pixel (light paths per pixel for lt, iterations for sppm).
- name: ExtraArgs
  type: STRING
  default: ""
  description: More `pathspace render` arguments, split at spaces (e.g. --width 1920 --height 1080).
steps:
- name: Render
  parameterSpace:
    taskParameterDefinitions:
    - name: Frame
      type: CHUNK[INT]
      range: "{{Param.Frames}}"
      chunks:
        defaultTaskCount: "{{Param.ChunkSize}}"
        rangeConstraint: NONCONTIGUOUS
  script:
    actions:
      onRun:
        command: bash
        args: ["{{Task.File.Render}}"]
    embeddedFiles:
    - name: Render
      type: TEXT
      data: |
        set -euo pipefail
        # The chunk's frames arrive as a range expression (e.g. 1-2 or 1,3), which --frames takes.
        # shellcheck disable=SC2206
        extra=({{Param.ExtraArgs}})
        exec "{{Param.Pathspace}}" render "{{Param.Scene}}" --edits "{{Param.Edits}}" \
          --frames "{{Task.Param.Frame}}" --integrator "{{Param.Integrator}}" \
          --spp "{{Param.Spp}}" -o "{{Param.Output}}" "${extra[@]}"
