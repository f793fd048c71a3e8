<!-- Blender comparison scene for the light-linking and shadow-linking presets
     (tools/blender/linking.py builds the same scene in Blender, z-up; Blender (x, y, z) is
     (x, z, -y) here): a diffuse sphere over a diffuse plane, two point lights of 1000 W each
     in Blender, intensity 1000 / (4 pi) = 79.577 here. Blender figures: see linking.py. -->
<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="9"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 2.5, 5" target="0, 0.3, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="96"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    <shape type="sphere" id="ball">
        <point name="center" x="0" y="1" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    <emitter type="point" id="key">
        <point name="position" x="0" y="3" z="0"/>
        <rgb name="intensity" value="79.577"/>
    </emitter>
    <emitter type="point" id="fill">
        <point name="position" x="3" y="2" z="2"/>
        <rgb name="intensity" value="79.577"/>
    </emitter>
</scene>
