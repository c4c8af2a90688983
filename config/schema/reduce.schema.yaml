$schema: "https://json-schema.org/draft/2020-12/schema"
$id: reduce.schema.yaml
title: Reduction settings of a scene
description: How DEM dumps are binned and averaged into depth profiles.
type: object
additionalProperties: false
default: {}
properties: {}
