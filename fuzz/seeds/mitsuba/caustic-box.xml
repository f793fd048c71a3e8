<!-- The caustic box: pathspace's demo scene for inspecting and editing light transport.
     A room with a glass sphere and a glass Stanford bunny on a glossy floor, lit by a spot light
     (the key) and a small area light in the ceiling (the fill), with a mirror on the left wall.
     Caustics: spot → glass → floor; reflections: floor and objects seen in the mirror.
     Render: pathspace render scenes/caustic-box.xml -o caustic-box.png -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="512"/>
    <default name="height" value="384"/>
    <default name="max_depth" value="12"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="50"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0.6, 1.7, 5.6" target="-0.1, 0.7, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="plaster"><rgb name="reflectance" value="0.75, 0.73, 0.70"/></bsdf>
    <bsdf type="diffuse" id="blue_plaster"><rgb name="reflectance" value="0.20, 0.32, 0.60"/></bsdf>
    <bsdf type="roughplastic" id="glossy_floor">
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.12"/>
        <float name="int_ior" value="1.5"/>
        <rgb name="diffuse_reflectance" value="0.30, 0.28, 0.26"/>
    </bsdf>
    <bsdf type="dielectric" id="glass"><float name="int_ior" value="1.5"/></bsdf>
    <bsdf type="conductor" id="silver_mirror"/>

    <!-- The room: 4 m wide, 3 m high, open towards the camera; the floor runs on under it. -->
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2" y="3"/><rotate x="1" angle="-90"/><translate z="1"/></transform>
        <ref id="glossy_floor"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world"><scale x="2" y="2"/><rotate x="1" angle="90"/><translate y="3"/></transform>
        <ref id="plaster"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="2" y="1.5"/><translate y="1.5" z="-2"/></transform>
        <ref id="plaster"/>
    </shape>
    <shape type="rectangle" id="left_wall">
        <transform name="to_world"><scale x="2" y="1.5"/><rotate y="1" angle="90"/><translate x="-2" y="1.5"/></transform>
        <ref id="plaster"/>
    </shape>
    <shape type="rectangle" id="right_wall">
        <transform name="to_world"><scale x="2" y="1.5"/><rotate y="1" angle="-90"/><translate x="2" y="1.5"/></transform>
        <ref id="blue_plaster"/>
    </shape>

    <shape type="rectangle" id="mirror">
        <transform name="to_world"><scale x="0.9" y="0.6"/><rotate y="1" angle="90"/><translate x="-1.98" y="1.1" z="-0.3"/></transform>
        <ref id="silver_mirror"/>
    </shape>

    <shape type="sphere" id="glass_sphere">
        <point name="center" x="0.75" y="0.5" z="-0.2"/>
        <float name="radius" value="0.5"/>
        <ref id="glass"/>
    </shape>

    <!-- Stanford bunny (meshes/README.md), base on the floor, about 0.93 m tall. -->
    <shape type="obj" id="glass_bunny">
        <string name="filename" value="meshes/stanford-bunny.obj"/>
        <transform name="to_world">
            <translate x="0.0168" y="-0.033" z="0.0015"/>
            <scale value="6"/>
            <rotate y="1" angle="20"/>
            <translate x="-0.65" z="0.1"/>
        </transform>
        <ref id="glass"/>
    </shape>

    <emitter type="spot" id="key_spot">
        <transform name="to_world"><lookat origin="0.1, 2.9, 0.9" target="0.05, 0.0, -0.1" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="60, 55, 48"/>
        <float name="cutoff_angle" value="26"/>
        <float name="beam_width" value="18"/>
    </emitter>

    <shape type="rectangle" id="fill_light">
        <transform name="to_world"><scale value="0.25"/><rotate x="1" angle="90"/><translate x="1.2" y="2.995" z="-1.2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="30, 32, 36"/></emitter>
    </shape>
</scene>
