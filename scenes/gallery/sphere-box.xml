<!-- Gallery, after the paper's fig. 8: a sphere in a box lit by a static spot light. The edit
     document sphere-box.edits.json makes three sequential manipulations, one per second of its
     timeline: t = 1 a path proxy enlarges the sphere's shadow, t = 2 a retarget moves the caustic
     onto the right wall, t = 3 a retarget stretches the diffuse light off the left wall across the
     floor (L X* D_left_wall X_floor@W). The paper's sphere is bumpy; ours is smooth glass.
     Render: pathspace render scenes/gallery/sphere-box.xml -o sphere-box.png -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="400"/>
    <default name="height" value="400"/>
    <default name="max_depth" value="10"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="39.3"/>
        <string name="fov_axis" value="smaller"/>
        <transform name="to_world">
            <lookat origin="0, 0, 3.85" target="0, 0, 0" up="0, 1, 0"/>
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

    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.80, 0.78, 0.74"/></bsdf>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.70, 0.08, 0.06"/></bsdf>
    <bsdf type="diffuse" id="green"><rgb name="reflectance" value="0.12, 0.45, 0.10"/></bsdf>
    <bsdf type="dielectric" id="glass"><float name="int_ior" value="1.5"/></bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><rotate x="1" angle="-90"/><translate y="-1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world"><rotate x="1" angle="90"/><translate y="1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><translate z="-1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="left_wall">
        <transform name="to_world"><rotate y="1" angle="90"/><translate x="-1"/></transform>
        <ref id="red"/>
    </shape>
    <shape type="rectangle" id="right_wall">
        <transform name="to_world"><rotate y="1" angle="-90"/><translate x="1"/></transform>
        <ref id="green"/>
    </shape>

    <shape type="sphere" id="sphere">
        <point name="center" x="0.1" y="-0.55" z="0.0"/>
        <float name="radius" value="0.45"/>
        <ref id="glass"/>
    </shape>

    <!-- The spot hangs high on the left, aimed past the sphere so that its caustic and shadow
         fall on the floor to the right; a dim ceiling light fills the box. -->
    <emitter type="spot" id="spot">
        <transform name="to_world"><lookat origin="-0.75, 0.95, 0.5" target="0.3, -1.0, -0.15" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="9, 8.5, 7.5"/>
        <float name="cutoff_angle" value="40"/>
        <float name="beam_width" value="30"/>
    </emitter>

    <shape type="rectangle" id="ceiling_light">
        <transform name="to_world"><scale x="0.25" y="0.2"/><rotate x="1" angle="90"/><translate y="0.998"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.78"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="6, 5.6, 5"/></emitter>
    </shape>
</scene>
