%YAML:1.0
---
rig_version: 1
clusters:
   -
      id: 0
      cameras:
         -
            role: reference
            width: 384
            height: 288
            fx: 600.
            fy: 600.
            cx: 1.9150000000000000e+02
            cy: 1.4350000000000000e+02
            distortion: [ 0., 0., 0., 0., 0. ]
            rotation: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
            translation: [ 0., 0., 0. ]
         -
            role: second
            width: 384
            height: 288
            fx: 600.
            fy: 600.
            cx: 1.9150000000000000e+02
            cy: 1.4350000000000000e+02
            distortion: [ 0., 0., 0., 0., 0. ]
            rotation: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
            translation: [ 1.0000000000000001e-01, 0., 0. ]
         -
            role: third
            width: 384
            height: 288
            fx: 600.
            fy: 600.
            cx: 1.9150000000000000e+02
            cy: 1.4350000000000000e+02
            distortion: [ 0., 0., 0., 0., 0. ]
            rotation: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
            translation: [ -1.0000000000000001e-01, 0., 0. ]
         -
            role: colour
            width: 384
            height: 288
            fx: 600.
            fy: 600.
            cx: 1.9150000000000000e+02
            cy: 1.4350000000000000e+02
            distortion: [ 0., 0., 0., 0., 0. ]
            rotation: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
            translation: [ 0., 0., 0. ]
