<!-- Gallery, after the paper's fig. 3 (BUDDHA): a glass statue on a stone floor under a spot light.
     Its caustic is reshaped by path retargeting and its shadow rotated by a path proxy
     (buddha.edits.json). The Happy Buddha is from the Stanford 3D Scanning Repository
     (../meshes/README.md).
     Render: pathspace render scenes/gallery/buddha.xml -o buddha.png -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="480"/>
    <default name="height" value="360"/>
    <default name="max_depth" value="12"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0.3, 1.9, 4.0" target="0.05, 0.45, -0.4" up="0, 1, 0"/>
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

    <bsdf type="diffuse" id="stone"><rgb name="reflectance" value="0.62, 0.60, 0.56"/></bsdf>
    <bsdf type="diffuse" id="wall_paint"><rgb name="reflectance" value="0.55, 0.50, 0.45"/></bsdf>
    <bsdf type="dielectric" id="glass"><float name="int_ior" value="1.5"/></bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="3" y="3"/><rotate x="1" angle="-90"/></transform>
        <ref id="stone"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="3" y="2"/><translate y="2" z="-2.4"/></transform>
        <ref id="wall_paint"/>
    </shape>

    <!-- Happy Buddha, 9.93 units tall with its base at y = 0: 1.2 m here. -->
    <shape type="obj" id="buddha">
        <string name="filename" value="../meshes/happy-buddha-100k.obj"/>
        <transform name="to_world">
            <scale value="0.12"/>
            <rotate y="1" angle="-15"/>
            <translate x="-0.15" z="-0.2"/>
        </transform>
        <ref id="glass"/>
    </shape>

    <emitter type="spot" id="key_spot">
        <transform name="to_world"><lookat origin="-1.3, 2.5, 1.3" target="0.25, 0.0, -0.8" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="40, 37, 32"/>
        <float name="cutoff_angle" value="30"/>
        <float name="beam_width" value="22"/>
    </emitter>

    <shape type="rectangle" id="fill_light">
        <transform name="to_world"><scale value="0.4"/><rotate x="1" angle="90"/><translate x="1.2" y="3.2" z="0.8"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="2.0, 2.2, 2.6"/></emitter>
    </shape>
</scene>
