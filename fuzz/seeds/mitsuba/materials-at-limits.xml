<?pathspace-case 0 | --integrator sppm |  ?>
<scene version="3.0.0">
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0, 1, 4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="2"/></sampler>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.7"/></bsdf>
    <shape type="sphere" id="ball"><point name="center" x="0" y="0.5" z="0"/><float name="radius" value="0.5"/><ref id="white"/></shape>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="lamp">
        <transform name="to_world"><rotate x="1" angle="90"/><translate y="2.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="5"/></emitter>
    </shape>
    <bsdf type="plastic" id="p10"><float name="int_ior" value="10"/></bsdf>
    <bsdf type="roughplastic" id="rp10"><float name="int_ior" value="1"/><float name="ext_ior" value="10"/><float name="alpha" value="4"/></bsdf>
    <bsdf type="roughdielectric" id="rd"><float name="int_ior" value="10"/><float name="alpha" value="1e-4"/><string name="distribution" value="ggx"/></bsdf>
    <bsdf type="conductor" id="c0"><rgb name="eta" value="0"/><rgb name="k" value="0"/></bsdf>
    <bsdf type="roughconductor" id="c100"><rgb name="eta" value="100"/><rgb name="k" value="100"/><float name="alpha" value="1e-4"/></bsdf>
    <shape type="sphere"><point name="center" x="-1" y="0.3" z="0.5"/><float name="radius" value="0.3"/><ref id="p10"/></shape>
    <shape type="sphere"><point name="center" x="1" y="0.3" z="0.5"/><float name="radius" value="0.3"/><ref id="rp10"/></shape>
    <shape type="sphere"><point name="center" x="0" y="1.3" z="0.5"/><float name="radius" value="0.3"/><ref id="rd"/></shape>
    <shape type="sphere"><point name="center" x="-1" y="1.3" z="0"/><float name="radius" value="0.3"/><ref id="c0"/></shape>
    <shape type="sphere"><point name="center" x="1" y="1.3" z="0"/><float name="radius" value="0.3"/><ref id="c100"/></shape>
</scene>
