<!-- Gallery, after the paper's fig. 5 ("BendyCaustics" off the mirror): a spot light strikes a
     mirror standing on the floor, and the mirror throws a bright patch of light onto the left
     wall. A pillar stands between them. bendy-mirror.edits.json retargets the reflected light
     lower down the wall, along a bent path that arcs over the pillar.
     Render: pathspace render scenes/gallery/bendy-mirror.xml -o bendy-mirror.png -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="480"/>
    <default name="height" value="360"/>
    <default name="max_depth" value="10"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="62"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="2.0, 1.7, 3.6" target="-0.5, 0.75, -1.0" up="0, 1, 0"/>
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

    <bsdf type="diffuse" id="plaster"><rgb name="reflectance" value="0.72, 0.70, 0.66"/></bsdf>
    <bsdf type="diffuse" id="green_plaster"><rgb name="reflectance" value="0.30, 0.55, 0.35"/></bsdf>
    <bsdf type="diffuse" id="wood"><rgb name="reflectance" value="0.45, 0.30, 0.18"/></bsdf>
    <bsdf type="conductor" id="silver_mirror"/>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2.5" y="3"/><rotate x="1" angle="-90"/><translate z="0.5"/></transform>
        <ref id="wood"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="2.5" y="1.5"/><translate y="1.5" z="-2.5"/></transform>
        <ref id="plaster"/>
    </shape>
    <shape type="rectangle" id="left_wall">
        <transform name="to_world"><scale x="3" y="1.5"/><rotate y="1" angle="90"/><translate x="-2.5" y="1.5" z="0.5"/></transform>
        <ref id="green_plaster"/>
    </shape>

    <!-- A mirror on the floor, leaning back and turned towards the left wall. -->
    <shape type="rectangle" id="mirror">
        <transform name="to_world">
            <scale x="0.5" y="0.7"/>
            <rotate x="1" angle="-12"/>
            <rotate y="1" angle="-62"/>
            <translate x="1.4" y="0.72" z="-0.9"/>
        </transform>
        <ref id="silver_mirror"/>
    </shape>

    <shape type="cube" id="pillar">
        <transform name="to_world"><scale x="0.15" y="0.55" z="0.15"/><translate x="-0.6" y="0.55" z="-1.0"/></transform>
        <ref id="plaster"/>
    </shape>

    <emitter type="spot" id="key_spot">
        <transform name="to_world"><lookat origin="-0.6, 2.8, 1.6" target="1.4, 0.72, -0.9" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="30, 28, 25"/>
        <float name="cutoff_angle" value="11"/>
        <float name="beam_width" value="8"/>
    </emitter>

    <shape type="rectangle" id="fill_light">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="90"/><translate x="0.3" y="3.0" z="1.0"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="3.0, 3.2, 3.6"/></emitter>
    </shape>
</scene>
