%YAML:1.0
---YAML:1.0
ÿ---
image_width:!%opencv-YAmPM
image_width:!%opencv-YAmPMLQ