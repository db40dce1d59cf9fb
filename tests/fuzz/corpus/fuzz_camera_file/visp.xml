<?xml version="1.0"?>
<root><camera><name>cam</name><image_width>640</image_width><image_height>480</image_height>
  <model><type>perspectiveProjWithoutDistortion</type><px>600</px><py>600</py><u0>319.5</u0><v0>239.5</v0></model>
  <model><type>perspectiveProjWithDistortion</type><px>600</px><py>600</py><u0>319.5</u0>
  <v0>239.5</v0><kud>-0.2</kud><kdu>0.21</kdu></model></camera></root>
